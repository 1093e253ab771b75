"""The box of a velocity polar diagram (issue 18): the paper's box where it holds every equilibrium of the pitch,
else grown to hold them; ``glide vpd --box``; the slider's one box per species; the progress of ``glide vpd``.

The polars of tests/data/polars are high-L/D airfoils whose main glide is faster than the paper's box. Their
equilibria are computed here (glidecore.analysis.equilibria), never written down: their default fit may change.
"""

import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from conftest import ALL_SPECIES, model
from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.equilibria import equilibria
from glidecore.analysis.vpd import BOX, BOX_CLEARANCE, BOX_MARGIN, BOX_STEP, STAGES, box_containing, box_for, velocity_polar_diagram
from glidecore.report import slider
from glidecore.report.species_figures import vpd_pitches
from glidecore.report.vpd_figure import draw_vpd
from glidecore.species import get_species

POLARS = Path(__file__).parent / "data" / "polars"
HIGH_LD = [POLARS / "e387.csv", POLARS / "naca4412_ar6.csv"]
PITCHES = (-5.0, 0.0, 2.0)  # deg: the glides of these wings run faster than vx = 1.25 at one of them at least
_POLAR_MODELS: dict = {}


def polar(path):
    if path not in _POLAR_MODELS:
        _POLAR_MODELS[path] = get_species(str(path)).coefficients()
    return _POLAR_MODELS[path]


def in_box(box, vx, vz):
    return box[0] <= vx <= box[1] and box[2] <= vz <= box[3]


def clear_in_box(box, vx, vz):
    """Inside ``box`` and at least BOX_CLEARANCE from each side (where the box is kept as it is)."""
    c = BOX_CLEARANCE
    return box[0] + c <= vx <= box[1] - c and box[2] + c <= vz <= box[3] - c


def cheap_vpd(species, deg, **kw):
    return velocity_polar_diagram(species, math.radians(deg), n_edge=3, n_takeoff=(2, 2), grid=41, orbits=False,
                                  trial=False, **kw)


# --- the rule -----------------------------------------------------------------------------------------------

def test_points_in_the_papers_box_keep_it_exactly():
    assert box_containing([], []) == BOX
    c = BOX_CLEARANCE
    assert box_containing([c, 1.25 - c, 0.7], [-c, -1.25 + c, -0.3]) == BOX  # clear of the edges by BOX_CLEARANCE
    assert box_containing([0.5, np.nan], [-0.5, -7.0]) == BOX  # non-finite points ignored


@pytest.mark.parametrize("vx, vz", [([1.2, 0.9], [-0.02, -0.4]), ([1.0], [0.0]), ([1.24], [-0.5]), ([0.6], [-1.23])])
def test_no_equilibrium_sits_on_a_side_of_the_box(vx, vz):
    # an airfoil's shallow glide (vz = -0.02) was drawn on the paper's top edge vz = 0
    b = box_containing(vx, vz)
    for x, z in zip(vx, vz):
        assert min(x - b[0], b[1] - x, z - b[2], b[3] - z) >= BOX_CLEARANCE, (x, z, b)
    for side, base in zip(b, BOX):  # a side moves by whole steps, and only the side the point was near
        assert (side - base) / BOX_STEP == round((side - base) / BOX_STEP)
    assert sum(s != base for s, base in zip(b, BOX)) == 1


@pytest.mark.parametrize("vx, vz", [([1.305, 0.94], [-0.04, -0.37]), ([3.2], [-0.34]), ([0.3], [-1.39]),
                                    ([2.9, 0.4], [-0.2, -1.9]), ([1.2501], [-0.1])])
def test_a_grown_box_is_the_smallest_tidy_box_with_the_margin(vx, vz):
    b = box_containing(vx, vz)
    assert (b[0], b[3]) == (0.0, 0.0)  # vx_min and vz_max stay
    hi, lo = max(vx), min(vz)
    for side, base, far in ((b[1], BOX[1], hi), (-b[2], -BOX[2], -lo)):
        if far <= base:
            assert side == base  # a side no point lies beyond is not moved
        else:  # 10 % beyond the farthest point, and the next multiple of 0.25
            assert side >= far * (1 + BOX_MARGIN) and side - BOX_STEP < far * (1 + BOX_MARGIN)
            assert side / BOX_STEP == round(side / BOX_STEP)
    assert all(in_box(b, x, z) for x, z in zip(vx, vz))


@pytest.mark.parametrize("sid", ALL_SPECIES)
def test_the_papers_box_stays_for_every_builtin_species_where_it_holds_the_equilibria(sid):
    c = model(sid)
    pitches = sorted({0.0, *(p for p, _ in vpd_pitches(sid, critical_points(c)))})
    for deg in pitches:
        eqs = equilibria(c, math.radians(deg))
        box = box_for(c, math.radians(deg))
        if all(clear_in_box(BOX, e.vx, e.vz) for e in eqs):
            assert box == BOX, (sid, deg)
        else:  # (the flying fish at the paper's -25 deg: its stable node is faster than vx = 1.25)
            assert box != BOX and box[0] == 0.0 and box[3] == 0.0
        assert all(in_box(box, e.vx, e.vz) for e in eqs), (sid, deg)
        d = cheap_vpd(c, deg)  # the diagram's default is that box, bit for bit
        assert d.box == box and d.box_source == ("paper" if box == BOX else "grown")


# --- high-L/D polars ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("path", HIGH_LD, ids=lambda p: p.stem)
@pytest.mark.slow
def test_a_high_ld_polar_gets_a_box_with_every_equilibrium_drawn(path):
    c = polar(path)
    outside_paper = 0
    for deg in PITCHES:
        eqs = equilibria(c, math.radians(deg))
        assert any(e.type.startswith("stable") for e in eqs), deg
        outside_paper += sum(not in_box(BOX, e.vx, e.vz) for e in eqs)
        d = cheap_vpd(str(path), deg)
        out = json.loads(json.dumps(d.as_dict()))
        assert [e["vx"] for e in out["equilibria"]] == [e.vx for e in eqs]
        assert out["equilibria"] and all(e["in_box"] for e in out["equilibria"]), (deg, out["box"])
        assert all(in_box(out["box"], e.vx, e.vz) for e in eqs)
        if any(not in_box(BOX, e.vx, e.vz) for e in eqs):
            assert out["box_source"] == "grown" and "grown" in out["box_reason"]
        # drawn: draw_vpd puts a marker on every stable equilibrium, inside the axes' limits
        ax = Figure().add_subplot(1, 1, 1)
        draw_vpd(ax, d, legend=False)
        marks = [ln.get_xydata()[0] for ln in ax.lines if ln.get_marker() not in ("None", "", None)
                 and len(ln.get_xydata()) == 1]
        for e in eqs:
            if e.type.startswith("stable"):
                assert any(np.allclose(m, (e.vx, e.vz)) for m in marks), (deg, e.type)
                assert ax.get_xlim()[0] <= e.vx <= ax.get_xlim()[1] and ax.get_ylim()[0] <= e.vz <= ax.get_ylim()[1]
    assert outside_paper  # the paper's box would hide some of them


@pytest.mark.parametrize("path", HIGH_LD, ids=lambda p: p.stem)
def test_the_box_of_several_pitches_holds_the_equilibria_of_each(path):
    c = polar(path)
    pitches = np.radians(np.arange(-8.0, 6.01, 0.5))
    box = box_for(c, pitches)
    eqs = [e for p in pitches for e in equilibria(c, p)]
    assert eqs and all(in_box(box, e.vx, e.vz) for e in eqs)
    assert box == box_containing([e.vx for e in eqs], [e.vz for e in eqs])
    assert box[1] >= max(box_for(c, p)[1] for p in pitches)


# --- glide vpd --box ----------------------------------------------------------------------------------------

@pytest.mark.slow
def test_cli_uses_a_valid_box_and_says_which_box(cli):
    r = cli("vpd", "snake", "--pitch", "5", "--box", "0", "2", "-1.5", "0.25", "--json", "--no-orbits",
            "--n-edge", "3", "--grid", "41")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["box"] == [0.0, 2.0, -1.5, 0.25] and out["box_source"] == "given"
    assert r.stderr == ""  # it holds both equilibria: no note
    r = cli("vpd", "snake", "--pitch", "5", "--no-orbits", "--n-edge", "3", "--grid", "41")
    assert r.returncode == 0 and "vz in [-1.25, 0] (rescaled): the paper's box" in r.stdout.splitlines()[0]
    path = HIGH_LD[0]
    r = cli("vpd", path, "--pitch", "0", "--no-orbits", "--n-edge", "3", "--grid", "41")
    assert r.returncode == 0 and "grown from the paper's box" in r.stdout.splitlines()[0]
    assert "outside the box" not in r.stdout


def test_cli_notes_an_equilibrium_a_given_box_leaves_out(cli):
    path = HIGH_LD[0]
    out_eq = [e for e in equilibria(polar(path), 0.0) if not in_box(BOX, e.vx, e.vz)]
    assert out_eq
    r = cli("vpd", path, "--pitch", "0", "--box", "0", "1.25", "-1.25", "0", "--json", "--no-orbits",
            "--n-edge", "3", "--grid", "41")
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glide: note: --box 0 1.25 -1.25 0 leaves out the ")
    assert all(f"{e.type} at vx {e.vx:.4f}" in lines[0] for e in out_eq)
    out = json.loads(r.stdout)
    assert [e["in_box"] for e in out["equilibria"]] == [in_box(BOX, e.vx, e.vz) for e in equilibria(polar(path), 0.0)]


@pytest.mark.parametrize("box, says", [
    (("0", "nan", "-1.25", "0"), "must be finite"),
    (("0", "1", "-inf", "0"), "must be finite"),
    (("1", "1", "-1.25", "0"), "VX_MIN < VX_MAX"),
    (("2", "1", "-1.25", "0"), "VX_MIN < VX_MAX"),
    (("0", "1", "0", "-1"), "VZ_MIN < VZ_MAX"),
    (("0", "1", "-1"), "takes 4 numbers"),
    (("0", "1", "-1", "x"), "takes 4 numbers"),
    (("0", "1e9", "-1", "0"), "beyond 100"),
])
def test_cli_refuses_a_bad_box_in_one_line(cli, box, says):
    r = cli("vpd", "snake", "--pitch", "5", "--box", *box, "--no-orbits")
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glide: error: --box") and says in lines[0], r.stderr


# --- the slider ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("sid", ALL_SPECIES)
def test_the_slider_keeps_the_papers_box_where_it_holds_every_frames_equilibria(sid):
    c = model(sid)
    diag = critical_points(c)
    pitches = slider.slider_pitches(diag, [p for p, _ in vpd_pitches(sid, diag)])
    box = slider.slider_box(c, pitches)
    eqs = [e for p in pitches for e in equilibria(c, math.radians(p))]
    assert all(in_box(box, e.vx, e.vz) for e in eqs)
    if all(clear_in_box(BOX, e.vx, e.vz) for e in eqs):
        assert box == BOX
    else:
        assert box != BOX and box[1] - box[0] == box[3] - box[2]  # square, as the page's plot area


@pytest.mark.parametrize("path", HIGH_LD[:1], ids=lambda p: p.stem)
@pytest.mark.slow
def test_slider_frames_of_a_high_ld_polar_draw_the_stable_equilibrium_inside_the_plot(path):
    c = polar(path)
    diag = critical_points(c)
    every = slider.slider_pitches(diag, [0.0])
    pitches = [every[0], 0.0, every[-1]]  # the window's ends and pitch 0: three frames are enough
    sl = slider.pitch_frames(c, diag, [0.0], pitches=pitches)
    box = tuple(sl["box"])
    assert box == slider.slider_box(c, pitches)
    axes = slider.axes_markup(box)
    hidden = 0
    for fr in sl["frames"]:
        circles = [(cls, float(x), float(y)) for cls, x, y in
                   re.findall(r'<circle class="eq ([a-z-]+)" cx="([-\d.]+)" cy="([-\d.]+)"', fr["svg"])]
        stable = [e for e in fr["equilibria"] if e["type"].startswith("stable")]
        assert stable, fr["pitch_deg"]
        hidden += sum(not in_box(BOX, e["vx"], e["vz"]) for e in stable)
        for e in stable:
            px, py = (float(v) for v in slider._px(e["vx"], e["vz"], box))
            hit = [(x, y) for cls, x, y in circles if cls == e["type"].replace(" ", "-")
                   and abs(x - px) <= 0.06 and abs(y - py) <= 0.06]
            assert hit, (fr["pitch_deg"], e, circles)
            x, y = hit[0]  # inside the plot area, and so inside the SVG's viewport
            assert axes["left"] <= x <= axes["left"] + axes["size"] and axes["top"] <= y <= axes["top"] + axes["size"]
            assert 0 <= x <= axes["width"] and 0 <= y <= axes["height"]
    assert hidden  # the paper's box would have left them out of the frames
    # the axes are those of the box: ticks from its corner to its far sides, labelled in rescaled velocity
    assert axes["xticks"][0] == {"px": axes["left"], "label": f"{box[0]:g}"}
    step = slider.tick_step(box[1] - box[0])
    for ticks, far, sign in ((axes["xticks"], box[1], 1), (axes["zticks"], box[2], -1)):
        last = float(ticks[-1]["label"])
        assert 0 <= sign * (far - last) < step and len(ticks) <= 9
        px = ticks[-1]["px"] - (axes["left"] if sign > 0 else axes["top"])
        assert px == pytest.approx(abs(last - (box[0] if sign > 0 else box[3])) / (box[1] - box[0]) * axes["size"])


def test_the_slider_axes_of_the_papers_box_are_unchanged():
    ax = slider.axes_markup()
    assert [t["label"] for t in ax["xticks"]] == ["0", "0.25", "0.5", "0.75", "1", "1.25"]
    assert [t["label"] for t in ax["zticks"]] == ["0", "-0.25", "-0.5", "-0.75", "-1", "-1.25"]
    assert [t["px"] for t in ax["xticks"]] == [52.0 + 80.0 * k for k in range(6)]
    assert [t["px"] for t in ax["zticks"]] == [12.0 + 80.0 * k for k in range(6)]


# --- progress -----------------------------------------------------------------------------------------------

def test_the_diagram_reports_its_stages_in_order():
    seen = []
    cheap_vpd("snake", 5.0, progress=lambda stage, done, total: seen.append((stage, done, total)))
    assert [s for s, _, _ in seen] == list(STAGES) + [None]
    assert [d for _, d, _ in seen] == list(range(len(STAGES) + 1)) and {t for _, _, t in seen} == {len(STAGES)}


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_glide_vpd_shows_a_progress_bar_on_a_terminal_only(monkeypatch):
    from glidecore.cli.figures import _StageBar

    term = _Terminal()
    monkeypatch.setattr("sys.stderr", term)
    bar = _StageBar(True)
    for k, stage in enumerate(STAGES):
        bar(stage, k, len(STAGES))
    bar(None, len(STAGES), len(STAGES))
    bar.close()
    shown = term.getvalue()
    assert "periodic orbits" in shown and f"stage {len(STAGES)}/{len(STAGES)}" in shown
    term = _Terminal()
    monkeypatch.setattr("sys.stderr", term)
    bar = _StageBar(False)  # --json
    bar("equilibria", 0, len(STAGES))
    bar.close()
    assert term.getvalue() == ""
