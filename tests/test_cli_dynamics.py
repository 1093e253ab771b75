"""The dynamics subcommands through the real entry point: JSON shape, agreement with the API, bad input."""

import json

import numpy as np

import pytest

from conftest import model, rad
from glidecore import simulate
from glidecore.analysis.equilibria import equilibria


def test_equilibria_json_matches_the_api(cli):
    r = cli("equilibria", "snake", "--pitch", "1", "--json")
    assert r.returncode == 0, r.stderr
    items = json.loads(r.stdout)
    api = equilibria(model("snake"), rad(1.0))
    assert len(items) == len(api) == 5
    for it, e in zip(items, api):
        assert set(it) >= {"pitch_deg", "gamma_deg", "alpha_deg", "v", "vx", "vz", "tau", "delta", "eigenvalues",
                           "type"}
        assert it["gamma_deg"] == np.rad2deg(e.gamma) and it["type"] == e.type
        assert len(it["eigenvalues"]) == 2 and all(len(z) == 2 for z in it["eigenvalues"])


def test_bifurcation_json(cli):
    r = cli("bifurcation", "kinematic_squirrel", "--json", "--samples", "50")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"folds", "hopf", "edges", "branch"} <= set(d)
    assert [round(h["pitch_deg"], 2) for h in d["hopf"]] == [-0.76, 5.62, 6.17]
    assert all({"pitch_deg", "gamma_deg", "omega", "lyapunov"} <= set(h) for h in d["hopf"])
    assert all({"pitch_deg", "gamma_deg", "reason"} <= set(e) for e in d["edges"])
    assert 45 <= len(d["branch"]) <= 55


def test_linearize_json(cli):
    r = cli("linearize", "constant", "--json", "--n", "20")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["n_equilibria"] == len(d["rows"]) >= 19
    assert d["max_pole_rel_error"] <= 1e-8 and d["max_gain_rel_error"] <= 1e-6


@pytest.mark.slow
def test_orbits_json(cli):
    r = cli("orbits", "sugar_glider", "--json")
    assert r.returncode == 0, r.stderr
    (b,) = json.loads(r.stdout)["branches"]
    assert abs(b["hopf_pitch_deg"] - 10.719) < 1e-3
    assert b["samples"] and all({"pitch_deg", "period", "gamma_min_deg", "gamma_max_deg", "stable"} <= set(s)
                                for s in b["samples"])
    assert not any(s["stable"] for s in b["samples"])


def test_basins_json(cli):
    r = cli("basins", "squirrel", "--pitch", "0", "--json", "--vx", "0.3", "1.0", "4", "--vz", "-0.2", "0", "2")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["n_launches"] == 8 == len(d["launches"])
    # the grid the options ask for, and each launch's fate checked by an independent adaptive integration
    assert sorted({x["vx"] for x in d["launches"]}) == pytest.approx([0.3, 0.3 + 0.7 / 3, 0.3 + 1.4 / 3, 1.0])
    assert sorted({x["vz"] for x in d["launches"]}) == pytest.approx([-0.2, 0.0])
    for launch in d["launches"]:
        g = simulate("squirrel", (launch["vx"], launch["vz"]), 0.0, t_max=60.0)
        if launch["outcome"] == -1:
            assert g.status == "alpha_range"
        else:
            a = d["attractors"][launch["outcome"]]
            assert g.status == "time_limit" and np.hypot(g.vx[-1] - a["vx"], g.vz[-1] - a["vz"]) < 1e-3


def test_manifolds_json(cli):
    r = cli("manifolds", "snake", "--pitch", "5", "--json")
    assert r.returncode == 0, r.stderr
    (s,) = json.loads(r.stdout)["saddles"]
    assert s["lambda_u"] > 0 > s["lambda_s"] and len(s["unstable"]) == len(s["stable"]) == 2


def test_bad_pitch_and_species(cli):
    for args in (("equilibria", "snake", "--pitch", "nan"), ("basins", "snake", "--pitch", "120"),
                 ("manifolds", "snake", "--pitch=-inf")):
        r = cli(*args)
        assert r.returncode == 2 and "not a pitch angle" in r.stderr and "Traceback" not in r.stderr
    r = cli("bifurcation", "snak")
    assert r.returncode == 2 and "snake" in r.stderr


def test_bad_numbers_get_one_clear_line(cli):
    for args, text in ((("basins", "squirrel", "--pitch", "0", "--vx", "0.1", "1", "0"), "whole count >= 1"),
                       (("basins", "squirrel", "--pitch", "0", "--t-max", "-1"), "must be positive"),
                       (("manifolds", "snake", "--pitch", "5", "--every", "0"), "--every 0"),
                       (("linearize", "snake", "--n", "1"), "whole number >= 2"),
                       (("bifurcation", "snake", "--samples", "1"), "n must be >= 2")):
        r = cli(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert text in r.stderr and "Traceback" not in r.stderr, (args, r.stderr)
