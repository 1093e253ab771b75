"""``glide figures``: write every figure of the paper (one file per panel and one per figure) and figures.json.

Files are ``fig<N><panel>.<fmt>`` per panel and ``fig<N>.<fmt>`` for the
composed figure (a single-panel figure has only the latter), in SVG, PDF or
PNG (SVG and PDF keep text as text). ``figures.json`` lists each figure with
its title, its files and its panels: caption, files and the numbers behind
the panel.
"""

from __future__ import annotations

import time
from pathlib import Path

from matplotlib.figure import Figure

from ..errors import ParameterError
from ..io.output import output_folder, write_atomic
from ..io.jsonfile import dumps
from .paper_figures import BUILDERS, PANELS
from .vpd_figure import FORMATS, save_figure


def parse_only(only) -> dict:
    """'5b,7c,S1' -> {'5': ['b'], '7': ['c'], 'S1': ['']}: figures and panel prefixes (every panel: [''])."""
    if only is None:
        return {k: [""] for k in BUILDERS}
    items = [s.strip() for s in (only.split(",") if isinstance(only, str) else only) if s.strip()]
    out: dict = {}
    for item in items:
        fig = next((k for k in sorted(BUILDERS, key=len, reverse=True) if item.upper().startswith(k.upper())), None)
        if fig is None:
            raise ParameterError(f"--only {item!r}: no such figure; the figures are {', '.join(BUILDERS)} "
                                 "(a panel as 5b or 7ci)")
        prefix = item[len(fig):].lower()
        if not any(p.startswith(prefix) for p in PANELS[fig]):
            raise ParameterError(f"--only {item!r}: figure {fig} has no panel {prefix!r}; its panels are "
                                 f"{', '.join(PANELS[fig])}")
        out.setdefault(fig, []).append(prefix)
    return out


def selected_panels(wanted: dict) -> int:
    """How many panels ``parse_only``'s selection draws."""
    return sum(sum(1 for p in PANELS[f] if any(p.startswith(x) for x in pre)) for f, pre in wanted.items())


def _json_ready(obj):
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _json_ready(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    return obj


def _one_figure(number, prefixes, out, formats, data_dir, compose, bar=None) -> dict:
    """Compute figure ``number``, draw its selected panels and the composed figure, write the files."""
    out = Path(out)
    if bar is not None:
        bar.set_postfix_str(f"figure {number}: computing")
    fig = BUILDERS[number](data_dir)
    panels = [p for p in fig.panels if any(p.panel.startswith(x) for x in prefixes)]
    entry = {"figure": number, "title": fig.title, "files": [], "panels": []}
    single = len(fig.panels) == 1
    for p in panels:
        if bar is not None:
            bar.set_postfix_str(f"figure {number}{p.panel}: drawing")
        files = []
        if not single:
            f = panel_figure(p)
            files = [save_figure(f, out / f"fig{number}{p.panel}.{fmt}").name for fmt in formats]
        entry["panels"].append({"panel": p.panel, "caption": p.caption, "files": files,
                                "numbers": _json_ready(p.numbers)})
        if bar is not None:
            bar.update(1)
    if compose or single:
        f = composed_figure(fig, panels)
        entry["files"] = [save_figure(f, out / f"fig{number}.{fmt}").name for fmt in formats]
    return entry


def panel_figure(p) -> Figure:
    """One panel alone, at its own size."""
    f = Figure(figsize=p.size)
    p.draw(f.add_subplot(1, 1, 1))
    f.tight_layout()
    return f


def _same_box(ax, first) -> None:
    """In a composed figure every panel drawn with equal scales (a VPD) gets the square box of the paper's
    panels: a grown box (the flying fish at -25 deg, vx to 2) would otherwise be a short, wide strip beside
    the others. Its scales then differ, and the panel says so."""
    if ax.get_aspect() != 1.0:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    if abs((x1 - x0) - abs(y1 - y0)) <= 1e-9 * max(1.0, abs(x1 - x0)):
        return
    ax.set_aspect("auto")
    ax.set_box_aspect(1.0)
    ax.text(0.99, 0.01, "vx and vz scales differ", transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
            color="0.3")


def composed_figure(fig, panels=None, title: bool = True) -> Figure:
    """The panels of ``fig`` (all, or ``panels``) on one page in the figure's layout, lettered."""
    panels = fig.panels if panels is None else panels
    rows, cols = fig.layout if len(panels) == len(fig.panels) else (1, len(panels))
    w = max(p.size[0] for p in panels)
    h = max(p.size[1] for p in panels)
    f = Figure(figsize=(w * cols, h * rows))
    axes = f.subplots(rows, cols, squeeze=False).ravel()
    for ax, p in zip(axes, panels):
        p.draw(ax)
        _same_box(ax, axes[0])
        if p.panel:
            ax.text(-0.12, 1.04, f"({p.panel})", transform=ax.transAxes, fontsize=11, fontweight="bold",
                    va="bottom")
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    if title:
        f.suptitle(f"Figure {fig.number}: {fig.title}", fontsize=12)
        f.tight_layout(rect=(0, 0, 1, 0.97))
    else:
        f.tight_layout()
    return f


def write_figures(out_dir="figures", only=None, formats=("svg", "png"), data_dir=None, progress: bool = True,
                  compose: bool = True, jobs: int | None = None) -> dict:
    """Compute and write the paper's figures into ``out_dir``; returns the content of figures.json.

    Parameters
    ----------
    out_dir : path-like
    only : str or list, optional
        Figures or panels, e.g. '5b,7c' (figure 5 panels b*, figure 7 panels c*) or '1,S3'; default all.
    formats : sequence of str
        Any of 'svg', 'pdf', 'png'.
    data_dir : path-like, optional
    progress : bool
        A progress bar over the panels on stderr.
    compose : bool
        Also write one composed file per figure.
    jobs : int, optional
        Worker processes (default: 2 when the machine has 2 cores or more and several figures are asked
        for; 1 draws in this process). Figures are independent, so they are shared out between workers.
    """
    import os

    from ..io.processes import run_in_pool

    from tqdm import tqdm

    formats = [f.lower().lstrip(".") for f in formats]
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ParameterError(f"--format {','.join(formats) or '(none)'}: give one or more of {', '.join(FORMATS)}")
    if jobs is None:
        jobs = min(2, os.cpu_count() or 1)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ParameterError(f"jobs must be a whole number >= 1, got {jobs!r}")
    out = output_folder(out_dir)
    wanted = parse_only(only)
    start = time.perf_counter()
    bar = tqdm(total=selected_panels(wanted), desc="figure panels", unit="panel", disable=not progress,
               leave=False)
    entries = {}
    try:
        if jobs == 1 or len(wanted) == 1:
            for number, prefixes in wanted.items():
                entries[number] = _one_figure(number, prefixes, out, formats, data_dir, compose, bar)
        else:
            # the heaviest first (figure 7 continues periodic orbits; 5 has twelve diagrams)
            order = sorted(wanted, key=lambda k: {"7": 0, "5": 1, "1": 2}.get(k, 3))
            def done(number, fut):
                entry = fut.result()
                entries[entry["figure"]] = entry
                bar.set_postfix_str(f"figure {entry['figure']} done")
                bar.update(len(entry["panels"]))

            # a failed figure or Ctrl-C stops the other workers at once
            run_in_pool(jobs, _one_figure, [(k, (k, wanted[k], str(out), formats, data_dir, compose), {})
                                            for k in order], done)
    finally:
        bar.close()
    listing = {"figures": [entries[k] for k in wanted], "seconds": round(time.perf_counter() - start, 2)}
    write_atomic(out / "figures.json", dumps(listing, indent=1))
    return listing
