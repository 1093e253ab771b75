"""Matplotlib's SVG made lighter for the pages (issue 34): the same drawing in about half the bytes.

Matplotlib writes every coordinate with six decimals of a point and every path command on a line of its own.
A page figure is at most a few hundred points wide and shown at 4/3 px per point, so :func:`compact_svg`
rounds the numbers of path data (``d``) and of marker placements (``x``, ``y`` of ``<use>``) to
``DECIMALS`` decimals of a point (a 0.005 pt error, 0.007 px), writes the path on one line with its
repeated line-to commands left implicit, and drops the RDF metadata block. Nothing else is touched: text, styles, ids, clip paths and transforms stay as written.
"""

from __future__ import annotations

import re

#: decimals of a point kept in path data and marker positions
DECIMALS = 2

_NUMBER = re.compile(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_PATH_D = re.compile(r'(<path\b[^>]*?\sd=")([^"]*)(")')
_USE = re.compile(r"<use\b[^>]*>")
_XY = re.compile(r'(\s(?:x|y)=")([^"]*)(")')
_METADATA = re.compile(r"\s*<metadata>.*?</metadata>", re.S)


def _short(match: re.Match) -> str:
    text = f"{round(float(match.group(0)), DECIMALS):.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


_TOKEN = re.compile(r"[A-Za-z]|" + _NUMBER.pattern)


def _numbers(value: str) -> str:
    return " ".join(_NUMBER.sub(_short, value).split())


def _path(d: str) -> str:
    """Path data with its numbers rounded and a line-to that follows a move-to or a line-to left implicit
    (SVG 1.1, 8.3.2: extra coordinate pairs after M or L are line-tos)."""
    out, last = [], ""
    for tok in _TOKEN.findall(d):
        if tok.isalpha():
            if not (tok == "L" and last in ("M", "L")):
                out.append(tok)
            last = tok
        else:
            out.append(_short(_NUMBER.fullmatch(tok)))
    return " ".join(out)


def compact_svg(svg: str) -> str:
    """``svg`` (matplotlib's output) with its path data and marker positions rounded to ``DECIMALS``
    decimals of a point and written on one line, and without its metadata block."""
    svg = _METADATA.sub("", svg, count=1)
    svg = _PATH_D.sub(lambda m: m.group(1) + _path(m.group(2)) + m.group(3), svg)
    return _USE.sub(lambda tag: _XY.sub(lambda m: m.group(1) + _numbers(m.group(2)) + m.group(3), tag.group(0)),
                    svg)
