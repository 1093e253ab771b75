"""The structure drawing: glidecore's layers and their imports as arrows, written to docs/structure.svg.

    python docs/structure.py

One box per layer (a subpackage or top-level module of glidecore; the facade ``glidecore/__init__.py``, which
imports from every layer on first use, is left out) and one arrow from a layer to each layer that one of its
modules imports, anywhere in the module (imports inside functions count). A layer sits one row above the
highest layer it imports, so every arrow points down; an import circle between layers has no such rows, and
:func:`rows` refuses it (ValueError naming the circle). ``tests/test_package.py`` checks that the committed
drawing is the one this script makes from the code, and that its arrows are the layers' imports.
"""

from __future__ import annotations

import ast
import html
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
PKG = DOCS.parent / "glidecore"
OUT = DOCS / "structure.svg"


def layers(pkg: Path = PKG) -> dict[str, set[str]]:
    """Layer -> the other layers its modules import (from the source, not by importing it)."""
    names = {p.stem for p in pkg.glob("*.py") if p.stem != "__init__"}
    names |= {p.name for p in pkg.iterdir() if (p / "__init__.py").is_file()}
    edges = {n: set() for n in names}
    for path in sorted(pkg.rglob("*.py")):
        rel = path.relative_to(pkg).with_suffix("").parts
        if rel == ("__init__",) or rel[0] not in names:
            continue
        here = list(rel[:-1])  # the package the file is in, below glidecore
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                mod = (node.module or "").split(".") if node.module else []
                if node.level:
                    base = here[:len(here) - (node.level - 1)] + mod
                elif mod[:1] == ["glidecore"]:
                    base = mod[1:]
                else:
                    continue
                targets = [base[0]] if base else [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name.split(".")[1] for a in node.names
                           if a.name.split(".")[0] == "glidecore" and "." in a.name]
            edges[rel[0]] |= {t for t in targets if t in names and t != rel[0]}
    return edges


def rows(edges: dict[str, set[str]]) -> list[list[str]]:
    """The layers by row, bottom first: a layer's row is one above the highest row it imports. Raises ValueError
    on an import circle (naming it)."""
    depth: dict[str, int] = {}
    path: list[str] = []

    def visit(n):
        if n in path:
            circle = path[path.index(n):] + [n]
            raise ValueError("import circle between layers: " + " -> ".join(circle))
        if n not in depth:
            path.append(n)
            depth[n] = 1 + max((visit(t) for t in edges[n]), default=-1)
            path.pop()
        return depth[n]

    for n in sorted(edges):
        visit(n)
    return [sorted(n for n in edges if depth[n] == r) for r in range(max(depth.values()) + 1)]


#: drawing sizes (px): the distance of two layers, a box's height, its width per character and padding, the
#: bulge of an arrow per pixel it spans
STEP, BOX_H, CHAR, PAD, BULGE = 26, 20, 7.2, 8, 0.45


def svg(edges: dict[str, set[str]]) -> str:
    """The drawing as SVG text (an arc diagram): the layers in one column, by row from the top (the layers nothing
    imports) to the bottom, the rows as bands numbered on the left; one arc on the right from each layer down to
    each layer it imports, ending in an arrowhead."""
    by_row = rows(edges)
    order = [n for r in reversed(by_row) for n in r]
    row_of = {n: r for r, names in enumerate(by_row) for n in names}
    w = max(len(n) for n in order) * CHAR + 2 * PAD
    x0, top = 40, 12
    y = {n: top + STEP * i + BOX_H / 2 for i, n in enumerate(order)}
    reach = max((abs(y[a] - y[b]) for a in edges for b in edges[a]), default=0.0)
    W, H = x0 + w + BULGE * reach + 30, top + STEP * len(order) + 8
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W:.0f}" height="{H:.0f}" '
           f'viewBox="0 0 {W:.0f} {H:.0f}" role="img" aria-labelledby="title">',
           f"<title id=\"title\">glidecore's layers in rows ({len(by_row) - 1} on top, 0 at the bottom), one arrow "
           "from each layer to each layer it imports: every arrow points down</title>",
           '<defs><marker id="head" viewBox="0 0 8 8" refX="8" refY="4" markerWidth="5" markerHeight="5" '
           'orient="auto"><path d="M0,0 L8,4 L0,8 z" fill="#456"/></marker></defs>',
           '<g font-family="sans-serif" font-size="10" fill="#567" text-anchor="end">']
    for r, names in enumerate(by_row):  # the rows: a band behind each, its number on the left
        y0, y1 = min(y[n] for n in names) - BOX_H / 2 - 2, max(y[n] for n in names) + BOX_H / 2 + 2
        shade = "#f3f5f8" if r % 2 else "#e8ecf2"
        out.append(f'<rect x="4" y="{y0:.1f}" width="{x0 + w - 4:.1f}" height="{y1 - y0:.1f}" fill="{shade}"/>'
                   f'<text x="{x0 - 8}" y="{(y0 + y1) / 2 + 3.5:.1f}">{r}</text>')
    out.append("</g>")
    out.append('<g stroke="#456" stroke-opacity="0.55" stroke-width="0.8" fill="none" marker-end="url(#head)">')
    right = x0 + w
    for a in order:
        for b in sorted(edges[a], key=order.index):
            assert row_of[b] < row_of[a]  # (rows() puts every import below its importer)
            ya, yb = y[a] - 3, y[b] + 3
            c = right + BULGE * (yb - ya)
            out.append(f'<path d="M{right:.1f},{ya:.1f} C{c:.1f},{ya:.1f} {c:.1f},{yb:.1f} {right + 1:.1f},{yb:.1f}"/>')
    out.append("</g>")
    out.append('<g font-family="monospace" font-size="12" text-anchor="middle">')
    for n in order:
        out.append(f'<rect x="{x0}" y="{y[n] - BOX_H / 2:.1f}" width="{w:.1f}" height="{BOX_H}" rx="4" fill="#fff" '
                   f'stroke="#345"/><text x="{x0 + w / 2:.1f}" y="{y[n] + 4:.1f}">{html.escape(n)}</text>')
    out += ["</g>", "</svg>", ""]
    return "\n".join(out)


def main() -> int:
    OUT.write_text(svg(layers()))
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
