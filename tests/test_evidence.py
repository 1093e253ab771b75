"""Evidence for every fold and Hopf point (issue 29): the planted-truth study on NeuralFoil polars computed at
1 deg and at 0.1 deg (tests/data/planted, made once by make_planted_polars.py there), a feature made by one
point, the jumps and gaps of computed polars, and what species files say about their points."""

import glob
import math
from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.aero.jumps import find_jumps
from glidecore.analysis.bifurcation import critical_points
from glidecore.analysis.evidence import ROBUST, _features, evidence, match
from glidecore.errors import DataFileError

PLANTED = Path(__file__).parent / "data" / "planted"
COARSE = sorted(glob.glob(str(PLANTED / "*_1deg.csv")))


def _study(path):
    coarse = load_species_file(path)
    fine = load_species_file(path.replace("_1deg", "_0.1deg"))
    ev = evidence(coarse)
    ref = _features(critical_points(coarse.coefficients()))
    truth = match(ref, _features(critical_points(fine.coefficients())))
    return ev, truth


def test_the_planted_polars_are_six_airfoils_at_two_reynolds_numbers():
    names = {Path(p).name.split("_re")[0] for p in COARSE}
    res = {Path(p).name.split("_re")[1].split("_")[0] for p in COARSE}
    assert len(names) >= 6 and len(res) >= 2 and len(COARSE) == len(names) * len(res)
    for p in COARSE:  # the 1-deg polar is the 0.1-deg polar at whole degrees (NeuralFoil: each angle alone)
        c = np.genfromtxt(p, delimiter=",", names=True)
        f = np.genfromtxt(p.replace("_1deg", "_0.1deg"), delimiter=",", names=True)
        whole = np.isin(np.round(f["alpha_deg"], 6), c["alpha_deg"])
        np.testing.assert_array_equal(f["cl"][whole], c["cl"])


@pytest.mark.parametrize("path", COARSE, ids=[Path(p).stem for p in COARSE])
def test_a_point_the_fine_data_lack_is_never_called_robust(path):
    """Every fold or Hopf point of the 1-deg fit that the 0.1-deg fit lacks exists in fewer than 95 % of the
    ensemble (the issue's done-criterion; the 0.1-deg fit is the truth)."""
    ev, truth = _study(path)
    assert ev.n_ok >= 0.9 * len(ev.members)
    for pe, t in zip(ev.points, truth):
        if t is None:
            assert pe.probability < ROBUST and pe.verdict == "uncertain", (pe.kind, pe.pitch_deg)


def test_the_intervals_hold_the_fine_data_s_points():
    """Every point that both fits have: the 0.1-deg pitch inside the 1-deg 5-95 % interval, for all of the
    study's 52 such points (docs: Uncertainty, the planted-truth table). Before the intervals were widened for
    the ensemble's size, one missed: the post-stall minimum of naca2412 at Re 7e4, by 0.011 deg."""
    misses, n = [], 0
    for path in COARSE:
        ev, truth = _study(path)
        for pe, t in zip(ev.points, truth):
            if t is None:
                continue
            n += 1
            lo, hi = pe.pitch_interval_deg
            p = math.degrees(t[1])
            if not lo <= p <= hi:
                misses.append((Path(path).stem, pe.kind, pe.pitch_deg, max(lo - p, p - hi)))
    assert n >= 40
    assert misses == []


@pytest.mark.parametrize("n", [2, 20, 59, 60, 138, 160, 1000])
def test_an_interval_holds_the_ensemble_quantiles_as_often_as_it_says(n):
    """Planted truth for :func:`_interval`: members drawn from a normal distribution whose 5 % and 95 %
    quantiles are known. Each end lies beyond its quantile in at least QUANTILE_CONFIDENCE of 4000 draws
    (a binomial 4-sigma allowance of 1.4 %), and not far more often once n allows it (at most 99.5 % for
    n >= 138), so the widening is the finite size's and no more. Below 59 members no order statistic can
    promise that: the interval is the members' range, beyond a quantile with probability 1 - 0.95^n."""
    from scipy.stats import norm

    from glidecore.analysis.evidence import QUANTILE_CONFIDENCE, _interval

    rng = np.random.default_rng(n)
    q05, q95 = norm.ppf(0.05), norm.ppf(0.95)
    draws = 4000
    lo_ok = hi_ok = 0
    for _ in range(draws):
        lo, hi = _interval(rng.standard_normal(n))
        lo_ok += lo <= q05
        hi_ok += hi >= q95
    allowance = 4 * math.sqrt(QUANTILE_CONFIDENCE * (1 - QUANTILE_CONFIDENCE) / draws)
    promised = min(QUANTILE_CONFIDENCE, 1 - 0.95 ** n)
    for share in (lo_ok / draws, hi_ok / draws):
        assert share >= promised - allowance
        if n >= 138:
            assert share <= 0.995
    assert _interval([1.0]) is None


def test_a_feature_made_by_one_point_is_not_robust(tmp_path):
    """A clean polar with one point lifted: its fit gets a fold pair there, which leaving that point out
    removes, so the pair exists in fewer than 95 % of the fits; the stall fold far from it stays robust."""
    t = np.genfromtxt(PLANTED / "naca4412_re2e5_1deg.csv", delimiter=",", names=True)
    a, cl, cd = t["alpha_deg"], t["cl"].copy(), t["cd"]
    k = int(np.flatnonzero(a == 30.0)[0])
    cl[k] += 0.25
    p = tmp_path / "bump.csv"
    p.write_text("alpha_deg,cl,cd\n" + "".join(f"{x:g},{y:.7f},{z:.7f}\n" for x, y, z in zip(a, cl, cd)))
    sp = load_species_file(p)
    ev = evidence(sp)
    near = [pe for pe in ev.points if abs(pe.alpha_deg - 30.0) < 2.0]
    assert near, "the lifted point makes folds near 30 deg"
    assert all(pe.probability < ROBUST for pe in near)
    clean = evidence(load_species_file(PLANTED / "naca4412_re2e5_1deg.csv"))
    stall = max(clean.points, key=lambda pe: pe.pitch_deg if pe.kind == "fold" else -99)
    assert stall.verdict == "robust"


def test_jumps_and_gaps_of_a_computed_polar_are_found_where_they_are_planted():
    t = np.genfromtxt(PLANTED / "e387_re2e5_0.1deg.csv", delimiter=",", names=True)
    keep = np.isclose((t["alpha_deg"] * 2) % 1, 0) | np.isclose((t["alpha_deg"] * 2) % 1, 1)  # every 0.5 deg
    a, cl, cd = t["alpha_deg"][keep], t["cl"][keep], t["cd"][keep]
    assert find_jumps(a, cl, a, cd) == []  # the smooth polar has none
    spike = cl.copy()
    spike[np.flatnonzero(a == 4.0)[0]] += 0.05
    (j,) = find_jumps(a, spike, a, cd)
    assert j.kind == "jump" and j.curve == "lift" and j.alpha_deg == 4.0
    shelf = cl.copy()
    shelf[(a >= 2.0) & (a <= 3.5)] += 0.08  # a laminar-bubble shelf: jumps at both of its ends
    found = {x.alpha_deg for x in find_jumps(a, shelf, a, cd)}
    assert found & {1.5, 2.0} and found & {3.5, 4.0}
    gone = (a > 20.0) & (a < 22.5)
    (g,) = find_jumps(a[~gone], cl[~gone], a[~gone], cd[~gone])
    assert g.kind == "gap" and (g.alpha_deg, g.alpha_end_deg) == (20.0, 22.5)


def test_species_files_say_what_their_points_are(tmp_path):
    (tmp_path / "p.csv").write_text((PLANTED / "e387_re2e5_1deg.csv").read_text())
    t = tmp_path / "s.toml"

    def load(unc):
        t.write_text(f'[data]\ntable = "p.csv"\n[uncertainty]\n{unc}\n')
        return load_species_file(t)

    e = load('points = "computed"').point_errors()
    assert e.kind == "computed" and e.perturbation() is None and "s.toml" in e.source
    e = load('points = "measured"\nsd = [0.01, 0.001]').point_errors()
    assert e.kind == "measured" and e.size == (0.01, 0.001)
    e = load('points = "digitised"').point_errors()
    assert e.kind == "digitised" and e.size == 0.02
    assert load_species_file(tmp_path / "p.csv").point_errors().kind == "computed"  # clean points: assumed
    from glidecore import get_species

    assert get_species("squirrel").point_errors().kind == "digitised"
    for bad, what in (('points = "guessed"', "points must be one of"), ('points = "measured"', "need sd"),
                      ('sd = [0.1, 0.1]', "sd is for measured points"),
                      ('points = "computed"\ndigitisation_error = 0.02', "for digitised points"),
                      ('points = "measured"\nsd = [0, 0]', "not both 0")):
        with pytest.raises(DataFileError, match=r"s\.toml: .*" + what):
            load(bad)


def test_measured_sd_per_point_from_the_table_columns(tmp_path):
    t = np.genfromtxt(PLANTED / "clarky_re2e5_1deg.csv", delimiter=",", names=True)
    (tmp_path / "m.csv").write_text("alpha_deg,cl,cd,cl_sd,cd_sd\n" + "".join(
        f"{a:g},{l:.7f},{d:.7f},{0.01 + 0.001 * k},0.0005\n" for k, (a, l, d) in enumerate(zip(t["alpha_deg"], t["cl"],
                                                                                           t["cd"]))))
    (tmp_path / "m.toml").write_text('[data]\ntable = "m.csv"\n[uncertainty]\npoints = "measured"\nsd = "columns"\n')
    e = load_species_file(tmp_path / "m.toml").point_errors()
    np.testing.assert_allclose(e.size[0], 0.01 + 0.001 * np.arange(t.size), rtol=1e-12)
    ev = evidence(load_species_file(tmp_path / "m.toml"), n=16)
    assert ev.errors.kind == "measured" and ev.n_ok == 16


# --- true statements on a user's pages ----------------------------------------------------------------------

def _margin_by_finite_differences(model, pitch, vx, vz):
    """-max Re(lambda) / max |lambda| of the Jacobian of the accelerations (eq 2.5-2.6) by central differences."""
    from glidecore.species import system_of

    sys_ = system_of(model)
    h = 1e-6
    J = np.empty((2, 2))
    for k, (dx, dz) in enumerate(((h, 0.0), (0.0, h))):
        ap = np.asarray(sys_.accelerations(vx + dx, vz + dz, pitch), float)
        am = np.asarray(sys_.accelerations(vx - dx, vz - dz, pitch), float)
        J[:, k] = (ap - am) / (2 * h)
    lam = np.linalg.eigvals(J)
    return -np.max(lam.real) / np.max(np.abs(lam))


@pytest.fixture(scope="module")
def user_pages(tmp_path_factory):
    """Two users' pages: a computed polar (NeuralFoil, with jumps at its stall) and measured curves (sd given)."""
    import glidecore.report.build as build

    root = tmp_path_factory.mktemp("user_species")
    (root / "polar.csv").write_text((PLANTED / "naca0012_re7e4_1deg.csv").read_text())
    (root / "mywing.toml").write_text('name = "My wing"\n[data]\ntable = "polar.csv"\n[uncertainty]\n'
                                      'points = "computed"\n[physical]\nchord_cm = 10\nepsilon = 0.05\n')
    (root / "curves.csv").write_text((PLANTED / "clarky_re7e4_1deg.csv").read_text())
    (root / "tunnel.toml").write_text('[data]\ntable = "curves.csv"\n[uncertainty]\npoints = "measured"\n'
                                      'sd = [0.01, 0.0008]\n[physical]\nchord_cm = 10\nepsilon = 0.05\n')
    out = tmp_path_factory.mktemp("user_report")
    build.build_reports(out, species=[str(root / "mywing.toml"), str(root / "tunnel.toml")], jobs=1,
                        progress=False, use_cache=False)
    return root, {n: (out / f"{n}.html").read_text() for n in ("mywing", "tunnel")}


def _text(html):
    import re
    from html import unescape

    return " ".join(unescape(re.sub(r"<[^>]+>", " ", html)).split())


def test_a_user_page_names_its_files_by_name_and_sha256(user_pages):
    import hashlib

    root, pages = user_pages
    for name, data in (("mywing", "polar.csv"), ("tunnel", "curves.csv")):
        html = pages[name]
        assert str(root) not in html and str(root.parent) not in html  # never a path of this machine
        for f in (f"{name}.toml", data):
            sha = hashlib.sha256((root / f).read_bytes()).hexdigest()
            assert f in html and sha in html
        text = _text(html)
        assert "from the published data" not in text
        assert f"Generated by glide" in text and f"from the user's species file {name}.toml" in text


def test_the_footer_says_published_data_only_for_shipped_species():
    import glidecore.report.build as build

    env = build._env()
    page = env.from_string('{% extends "base.html.j2" %}')
    assert "from the published data;" in page.render(version="x")
    assert "from the published data;" in page.render(version="x", user_file=None)
    mixed = _text(page.render(version="x", user_files=["a.toml"]))
    assert "from the published data and the user's species file a.toml" in mixed


def test_a_user_page_names_the_kind_of_its_points(user_pages):
    _, pages = user_pages
    comp, meas = _text(pages["mywing"]), _text(pages["tunnel"])
    assert "The points are computed (stated in mywing.toml)" in comp and "2 %" not in comp.split("Lift and drag")[0]
    assert "The points are measured (stated in tunnel.toml)" in meas
    assert "sd 0.01 in C_L and 0.0008 in C_D" in meas
    assert "refits with Gaussian measurement errors (the sd of the species file) of 0.01 in C_L" in meas
    assert "digitisation" not in comp.lower().split("how sure are these points")[1].split("interactive pitch")[0]


def test_a_computed_polar_s_jumps_are_named_with_their_angles(user_pages):
    a, cl, cd = (np.genfromtxt(PLANTED / "naca0012_re7e4_1deg.csv", delimiter=",", names=True)[k]
                 for k in ("alpha_deg", "cl", "cd"))
    jumps = find_jumps(a, cl, a, cd)
    assert jumps
    coeffs = _text(user_pages[1]["mywing"]).split("Lift and drag coefficients")[1].split("Equilibrium glides")[0]
    for j in jumps:
        assert f"jump of the computed polar lift at {j.alpha_deg:.4g} deg" in coeffs


def test_every_fold_and_hopf_point_on_a_user_page_carries_its_evidence(user_pages):
    import re

    for name in ("mywing", "tunnel"):
        table = _text(user_pages[1][name].split('id="critical-points"')[1].split("</table>")[0])
        rows = re.findall(r"(robust|uncertain): exists in (\d+) % of (\d+) fits, pitch 5.95 % (-?[\d.]+) to (-?[\d.]+)",
                          table)
        assert rows
        for verdict, pct, n, lo, hi in rows:
            assert (verdict == "robust") == (int(pct) >= 95) or verdict == "uncertain"
            assert int(n) >= 150 and float(lo) <= float(hi)


def test_the_linear_analysis_uses_an_equilibrium_with_a_clear_margin(user_pages):
    import re

    root, pages = user_pages
    for name in ("mywing", "tunnel"):
        model = load_species_file(root / f"{name}.toml").coefficients()
        diag = critical_points(model)
        t = _text(pages[name].split('id="transfer-function"')[1].split("</table>")[0])
        m = re.search(r"at pitch (-?[\d.]+) deg, glide angle (-?[\d.]+) deg, speed ([\d.]+)", t)
        pitch, gamma, v = (float(x) for x in m.groups())
        g = math.radians(gamma)
        vx, vz = v * math.cos(g), -v * math.sin(g)
        assert _margin_by_finite_differences(model, math.radians(pitch), vx, vz) >= 0.05
        alpha = math.radians(pitch + gamma)
        for a in [p.alpha for p in list(diag.folds) + list(diag.hopf)] + list(model.alpha_range):
            assert abs(a - alpha) >= math.radians(1.0) - 1e-3  # not on a fold, a Hopf point or the data's end


def test_an_edge_at_a_pitch_that_pitch_refuses_comes_with_the_reason(cli):
    """The squirrel's branch ends past -90 deg (CL = 0 beyond a vertical dive): --pitch refuses that pitch, and
    the page's edge and the command's text say why."""
    from glidecore import get_species
    from glidecore.report.page_data import _edges

    model = get_species("squirrel").coefficients()
    edges = _edges(critical_points(model), model)
    far = [e for e in edges if abs(e["pitch_deg"]) > 90]
    assert far and all(e["refused"] and "[-90, 90]" in e["refused"] for e in far)
    assert all(e["refused"] is None for e in edges if abs(e["pitch_deg"]) <= 90)
    r = cli("equilibria", "squirrel", "--pitch", f"{far[0]['pitch_deg']:.4f}")
    assert r.returncode == 2 and "[-90, 90]" in r.stderr  # what the page says --pitch does, it does
    r = cli("bifurcation", "squirrel")
    line = next(x for x in r.stdout.splitlines() if f"{far[0]['pitch_deg']:.4f}" in x and "edge" in x)
    assert "beyond the pitches --pitch accepts" in line


def test_glide_bifurcation_json_carries_probability_and_interval(cli):
    import json

    r = cli("bifurcation", PLANTED / "sd7003_re7e4_1deg.csv", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 0 and d["evidence"]["errors"]["kind"] == "computed"
    ev = evidence(load_species_file(PLANTED / "sd7003_re7e4_1deg.csv"))
    for f, pe in zip(d["folds"] + d["hopf"], [p for p in ev.points if p.kind == "fold"] +
                     [p for p in ev.points if p.kind == "hopf"]):
        e = f["evidence"]
        assert e["probability"] == pe.probability and e["pitch_interval_deg"] == pe.pitch_interval_deg
        assert e["verdict"] == ("robust" if pe.probability >= ROBUST and not pe.artefact else "uncertain")


def test_a_user_page_shows_a_refused_edge_only_with_its_reason(user_pages):
    """The measured Clark Y's branch ends at CL = 0 beyond -90 deg of pitch (its zero-lift angle is negative):
    the page names that edge only with why --pitch refuses it; the other edges are plain rows."""
    import re

    from glidecore.report.page_data import _edges

    root, pages = user_pages
    model = load_species_file(root / "tunnel.toml").coefficients()
    edges = _edges(critical_points(model), model)
    far = [e for e in edges if abs(e["pitch_deg"]) > 90]
    assert far
    table = _text(pages["tunnel"].split('id="critical-points"')[1].split("</table>")[0])
    for e in far:
        assert (f"the branch ends at pitch {e['pitch_deg']:.1f} deg ({e['reason']}), which --pitch refuses: "
                f"--pitch {e['pitch_deg']:.6g} is not a pitch angle: give degrees in [-90, 90]") in table
        assert f"edge {e['pitch_deg']:.4f}" not in table  # never as a plain row with a pitch --pitch refuses
    for e in edges:
        if abs(e["pitch_deg"]) <= 90:
            assert re.search(rf"edge {e['pitch_deg']:.4f} {e['gamma_deg']:.4f} branch ends: {e['reason']}", table)


def test_the_evidence_reads_the_same_under_every_hash_seed():
    """The warnings name the fits a point is missing in, most first; ties were ordered by a set of strings,
    so the chukar's text changed with PYTHONHASHSEED (found by tests/golden_dump.py). Two interpreters with
    different hash seeds now print the same JSON."""
    import os
    import subprocess
    import sys

    code = ("import json; from glidecore.analysis.evidence import evidence; from glidecore import get_species\n"
            "ev = evidence(get_species('chukar'))\n"
            "print(json.dumps([ev.warnings(), [p.as_dict() for p in ev.points]], sort_keys=True))")
    outs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outs.append(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                   check=True).stdout)
    assert "missing most in" in outs[0]
    assert outs[0] == outs[1]
