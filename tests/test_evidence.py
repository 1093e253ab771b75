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
    """Every point that both fits have: the 0.1-deg pitch inside the 1-deg 5-95 % interval. Over the whole
    study (about 55 such points) at most one misses, and by less than 0.05 deg (measured: one, the post-stall
    minimum of naca2412 at Re 7e4, by 0.011 deg; docs: Uncertainty, the planted-truth table)."""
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
    assert len(misses) <= 1 and all(m[3] < 0.05 for m in misses), misses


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
