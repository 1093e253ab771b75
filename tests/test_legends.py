"""Legends hide no data: every saver of a figure settles its legends first (glidecore/io/legends.py), and
after that no legend's box covers a plotted point, on made-up figures and on glide's own figures."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from glidecore.io.legends import covered_points, data_points, settle_legends

REPO = Path(__file__).resolve().parent.parent


def legends_clear(fig) -> list[str]:
    """The legends of ``fig`` (insets too) that cover plotted points, as 'title: n points'."""
    bad = []
    for ax in fig.get_axes():
        for a in [ax, *ax.child_axes]:
            n = covered_points(a)
            if n:
                bad.append(f"{a.get_title() or a.get_ylabel()!r}: {n} points under the legend")
    return bad


def test_a_legend_on_the_curves_is_moved_off_them():
    fig = Figure(figsize=(5, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    t = np.linspace(0, 10, 400)
    ax.plot(t, 1 + 0.1 * np.sin(t), label="a")  # both curves along the top: the upper right holds them
    ax.plot(t, 0.9 + 0.1 * np.cos(t), label="b")
    ax.set_ylim(0, 1.2)
    ax.legend(loc="upper right")
    fig.tight_layout()
    assert covered_points(ax) > 0  # the measure sees what the newcomer saw
    settle_legends(fig)
    assert covered_points(ax) == 0 and legends_clear(fig) == []
    b = ax.get_legend().get_window_extent(fig._get_renderer())
    assert b.y1 <= ax.get_window_extent().y1 + 1  # inside the axes, below the curves


def test_a_legend_with_no_free_place_inside_goes_outside_and_clear_of_the_neighbours():
    fig = Figure(figsize=(10, 3.6))
    axes = fig.subplots(1, 3)
    rng = np.random.default_rng(1)
    for ax in axes:  # data everywhere in each panel, as the scenario plots' three panels
        for k in range(12):
            ax.plot(np.linspace(0, 1, 60), rng.random(60), lw=0.8, label=f"run {k}" if k < 3 else None)
        ax.legend(fontsize=7)
    fig.tight_layout()
    assert all(covered_points(ax) > 0 for ax in axes)
    settle_legends(fig)
    assert legends_clear(fig) == []


def test_reference_lines_and_shading_are_not_data_points():
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1])
    ax.axhline(0.5)
    ax.fill_between([0, 1], [0, 0], [1, 1], alpha=0.2)
    fig.tight_layout()
    p = data_points(ax)
    # only the diagonal: its two vertices and the points between them, every 2 pixels
    x, y = ax.transData.inverted().transform(p).T
    assert np.allclose(x, y, atol=1e-9) and len(p) > 50


def test_every_saver_of_a_figure_settles_its_legends_first():
    """Each function in glidecore that calls ``savefig`` calls ``settle_legends`` before it (a saver that
    does not would write a figure whose legend may hide data)."""
    missing, savers = [], 0
    for path in sorted((REPO / "glidecore").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef):
                continue
            calls = [(n.lineno, n.func.attr if isinstance(n.func, ast.Attribute) else getattr(n.func, "id", ""))
                     for n in ast.walk(fn) if isinstance(n, ast.Call)]
            saves = [ln for ln, name in calls if name == "savefig"]
            if not saves:
                continue
            savers += 1
            settles = [ln for ln, name in calls if name == "settle_legends"]
            if not settles or min(settles) > min(saves):
                missing.append(f"{path.relative_to(REPO)}:{fn.name}")
    assert savers >= 4
    # the index's thumbnails (page_data.thumbnail) have no legend: they are drawn without labels
    assert missing == ["glidecore/report/page_data.py:_thumbnail"] or not missing, missing


def test_the_report_figures_of_a_species_have_clear_legends():
    import glidecore as g
    from glidecore.analysis.vpd import velocity_polar_diagram
    from glidecore.report import species_figures as sf

    sp = g.get_species("snake")
    model = sp.coefficients()
    diag = g.critical_points(model)
    figs = [sf.coefficient_figure(sp, model), sf.bifurcation_figure("snake", model, diag, [0.0, 5.0])]
    for deg in (0.0, 5.0):
        d = velocity_polar_diagram(model, math.radians(deg), n_edge=6, n_takeoff=(3, 2), grid=61, orbits=False)
        figs.append(sf.vpd_panel(d))
    for fig in figs:
        assert any(ax.get_legend() for ax in fig.get_axes())
        settle_legends(fig)
        assert legends_clear(fig) == []


@pytest.mark.slow
def test_every_paper_figure_has_clear_legends():
    from glidecore.report.figure_set import composed_figure, panel_figure
    from glidecore.report.paper_figures import BUILDERS

    with_legend = 0
    for number, build in BUILDERS.items():
        fig = build(None)
        for f in [composed_figure(fig)] + ([panel_figure(p) for p in fig.panels] if len(fig.panels) > 1 else []):
            settle_legends(f)
            with_legend += sum(ax.get_legend() is not None for ax in f.get_axes())
            assert legends_clear(f) == [], number
    assert with_legend >= 10


@pytest.mark.parametrize("sid", ["snake", "squirrel", "sugar_glider"])
def test_the_bifurcation_insets_hide_no_part_of_the_main_branch(sid):
    import glidecore as g
    from glidecore.report import species_figures as sf

    sp = g.get_species(sid)
    model = sp.coefficients()
    diag = g.critical_points(model)
    fig = sf.bifurcation_figure(sid, model, diag, [p for p, _ in sf.vpd_pitches(sid, diag)])
    ax = fig.get_axes()[0]
    assert ax.child_axes and ax.child_axes[0].get_title() == "the whole branch"
    pts = data_points(ax)  # the main diagram's branch (the snake's runs from pitch -10.5 to -1.3 in the window)
    assert len(pts) > 100
    r = fig._get_renderer()
    for ins in ax.child_axes:  # no point of the main diagram under an inset, nor the legend under one
        b = ins.get_tightbbox(r)
        under = (pts[:, 0] >= b.x0) & (pts[:, 0] <= b.x1) & (pts[:, 1] >= b.y0) & (pts[:, 1] <= b.y1)
        assert not under.any(), (ins.get_title(), int(under.sum()))
        assert not b.overlaps(ax.get_legend().get_window_extent(r)), ins.get_title()


def test_a_scenario_plot_shows_coinciding_runs_and_its_legends_hide_no_curve(monkeypatch):
    """The kinematic squirrel's unstable_orbit scenario: two runs that nearly coincide (the later one had hidden
    the earlier) and legends that sat on the curves."""
    from types import SimpleNamespace

    import glidecore.io.output as output
    from glidecore.scenarios.checks import Outcome
    from glidecore.scenarios.hosts import Run
    from glidecore.scenarios.run import _plot_png

    t = np.linspace(0, 30, 600)
    runs = []
    for k, label in enumerate(("inside the orbit", "outside the orbit")):
        g = np.radians(20 + 5 * np.sin(t) * np.exp(0.01 * t) + 1e-3 * k)
        data = {"gamma": g, "pitch": np.zeros_like(t), "v": 0.8 + 0.1 * np.cos(t), "vx": 0.8 * np.cos(g),
                "vz": -0.8 * np.sin(g)}
        runs.append(Run("fmpy", t, data, "stop time", label=label))
    scenario = SimpleNamespace(units="rescaled", name="unstable_orbit")
    outcome = Outcome(True, {"gamma_deg": 20.0}, {"gamma_deg": 20.1}, {"gamma_deg": 0.5})
    seen = []
    real = output.figure_png

    def capture(fig, *a, **kw):
        data = real(fig, *a, **kw)  # the legends are settled inside, as for every figure glide writes
        seen.append(fig)
        return data

    monkeypatch.setattr(output, "figure_png", capture)
    assert _plot_png(scenario, runs, outcome)[:8] == b"\x89PNG\r\n\x1a\n"
    (fig,) = seen
    assert legends_clear(fig) == []
    for ax in fig.get_axes():  # the first run is drawn wider, beneath the second: both show where they coincide
        widths = [ln.get_linewidth() for ln in ax.get_lines() if ln.get_label() in ("inside the orbit", "outside the orbit")]
        if widths:
            assert widths[0] > widths[1]
