"""The bootstrap of the kinematic squirrel: the pipeline per resample, the summary, serial against a local
Dask cluster (bit-identical for one seed), the command line."""

import json
import math

import numpy as np
import pytest

from glidecore.analysis.uncertainty import bootstrap_kinematic, draws, one_resample, _trial_data


def test_all_trials_once_is_the_paper_fit():
    """The reference resample (every trial once) reproduces the kinematic squirrel's own Hopf points."""
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.species import get_species

    numbers, trials, recipe, _ = _trial_data()
    grid = np.linspace(0.2, 0.7, 11)
    ref = one_resample(list(range(len(trials))), trials, recipe, grid)
    want = critical_points(get_species("kinematic_squirrel").coefficients())
    assert len(numbers) == 15
    assert [h[0] for h in ref.hopf] == pytest.approx([h.pitch for h in want.hopf], abs=1e-12)
    assert [h[2] for h in ref.hopf] == [1 if h.lyapunov > 0 else -1 for h in want.hopf]
    assert ref.unstable_orbit_near_0  # the paper's unstable orbit near pitch 0 (subcritical Hopf at -0.76 deg)


def test_draws_are_seeded_with_replacement():
    a, b = draws(50, 15, 3), draws(50, 15, 3)
    assert np.array_equal(a, b) and a.shape == (50, 15) and a.min() >= 0 and a.max() <= 14
    assert any(len(set(row)) < 15 for row in a)  # with replacement
    assert not np.array_equal(a, draws(50, 15, 4))


def test_sparse_resamples_are_counted_as_failed():
    numbers, trials, recipe, _ = _trial_data()
    r = one_resample([0, 0], trials, recipe, np.linspace(0.2, 0.7, 5))  # two copies of one trial only
    if r.error:
        assert "bins" in r.error
    # and a whole bootstrap reports its failures instead of dropping them
    res = bootstrap_kinematic(12, seed=5)
    s = res.summary()
    assert s["resamples"] == 12 and s["succeeded"] + s["failed"] == 12


def test_summary_frequencies_and_intervals_are_consistent():
    res = bootstrap_kinematic(30, seed=2)
    s = res.summary()
    for f in res.feature_table():
        assert 0.0 <= f["frequency"] <= 1.0 and f["n"] == round(f["frequency"] * s["succeeded"])
        if f["n"]:
            lo, hi = f["pitch_interval_deg"]
            assert lo <= hi and abs(0.5 * (lo + hi) - f["pitch_deg"]) <= 1.0 + 1e-9
    b = res.bands()
    for k in ("cl", "cd", "cl_over_cd"):
        assert np.all(np.array(b[k]["p5"]) <= np.array(b[k]["p50"]) + 1e-15)
        assert np.all(np.array(b[k]["p50"]) <= np.array(b[k]["p95"]) + 1e-15)
    c = res.sem_comparison()
    assert c["bins"] and all(r["cl_bootstrap_std"] > 0 and r["cl_sem"] > 0 for r in c["bins"])


@pytest.mark.slow
def test_serial_and_a_two_worker_local_cluster_agree_bit_for_bit():
    pytest.importorskip("dask.distributed")
    serial = bootstrap_kinematic(20, seed=7, executor="serial").as_dict()
    dask = bootstrap_kinematic(20, seed=7, executor="dask", workers=2, chunk=4).as_dict()
    for d in (serial, dask):
        d.pop("seconds")
        d.pop("executor")
    assert json.dumps(serial, sort_keys=True) == json.dumps(dask, sort_keys=True)


@pytest.mark.slow
def test_an_existing_scheduler_gets_the_same_work():
    dd = pytest.importorskip("dask.distributed")
    with dd.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = bootstrap_kinematic(8, seed=11, executor="dask", scheduler=cluster.scheduler_address, chunk=3)
    serial = bootstrap_kinematic(8, seed=11)
    assert [r.hopf for r in remote.resamples] == [r.hopf for r in serial.resamples]


def test_cli_uncertainty(cli, tmp_path):
    r = cli("uncertainty", "kinematic_squirrel", "--resamples", "10", "--seed", "3", "--serial", "--json",
            "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["summary"]["resamples"] == 10 and len(d["resamples"]) == 10
    assert json.loads((tmp_path / "uncertainty_kinematic_squirrel.json").read_text())["seed"] == 3
    r = cli("uncertainty", "kinematic_squirrel", "--resamples", "6", "--serial")
    assert r.returncode == 0 and "Hopf point at -0.755 deg" in r.stdout and "unstable periodic orbit" in r.stdout
    r = cli("uncertainty", "constant", "--resamples", "6", "--serial")
    assert r.returncode == 2 and "no digitised points" in r.stderr
    r = cli("uncertainty", "snake", "--resamples", "6", "--serial", "--digitisation-error", "1.5")
    assert r.returncode == 2 and "fraction" in r.stderr
    r = cli("uncertainty", "kinematic_squirrel", "--resamples", "1", "--serial")
    assert r.returncode == 2 and ">= 2" in r.stderr
    r = cli("uncertainty", "kinematic_squirrel", "--resamples", "4", "--workers", "0")
    assert r.returncode == 2 and "--workers" in r.stderr


@pytest.mark.slow
def test_digitisation_check_of_a_wind_tunnel_species(cli):
    """Zero noise reproduces the fit; 2 % noise moves the folds; serial and Dask agree; the CLI reports it."""
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.analysis.uncertainty import digitisation_check
    from glidecore.species import get_species

    res = digitisation_check("squirrel", 16, fraction=1e-12, seed=0)
    want = [f.pitch for f in critical_points(get_species("squirrel").coefficients()).folds]
    for r in res.ok:
        assert sorted(p for p, _ in r.folds) == pytest.approx(sorted(want), abs=1e-6)
    a = digitisation_check("sugar_glider", 12, seed=4).as_dict()
    pytest.importorskip("dask.distributed")
    b = digitisation_check("sugar_glider", 12, seed=4, executor="dask", workers=2, chunk=5).as_dict()
    for d in (a, b):
        d.pop("seconds")
        d.pop("executor")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert a["sem_comparison"] is None and a["fraction"] == 0.02
    r = cli("uncertainty", "squirrel", "--resamples", "8", "--serial")
    assert r.returncode == 0 and "digitisation errors of 2 %" in r.stdout and "fold point at 2.021 deg" in r.stdout
