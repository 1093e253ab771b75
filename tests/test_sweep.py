"""Parameter sweeps: the sweep file, transformed coefficients against independent relations, the Parquet
store (one call to open, resumable), serial against Dask."""

import json
import math

import numpy as np
import pytest

from glidecore.analysis.sweep import load_sweep, open_sweep, parse_sweep, run_sweep
from glidecore.errors import DataFileError, ParameterError

SWEEP = """
[sweep]
species = ["squirrel", "constant"]
pitch_deg = {start = -2.0, stop = 2.0, num = 3}
cl_scale = [1.0, 1.2]
alpha_shift_deg = [0.0, 1.5]
launch = [[0.5, 0.0], [1.0, -0.2]]
"""


def test_a_shift_of_the_curves_moves_every_fold_by_the_same_pitch():
    """theta = alpha - gamma: moving CL, CD by delta in alpha moves each fold and Hopf point by +delta."""
    from glidecore.aero.transform import TransformedCoefficients
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.species import coefficients_of

    for sid in ("squirrel", "sugar_glider"):
        base = critical_points(coefficients_of(sid))
        moved = critical_points(TransformedCoefficients(coefficients_of(sid), shift=math.radians(1.5)))
        for a, b in ((base.folds, moved.folds), (base.hopf, moved.hopf)):
            assert [x.pitch + math.radians(1.5) for x in a] == pytest.approx([x.pitch for x in b], abs=1e-9)
            assert [x.gamma for x in a] == pytest.approx([x.gamma for x in b], abs=1e-9)


def test_scaling_both_coefficients_keeps_the_glide_angles_and_scales_the_speed():
    """CL, CD -> k CL, k CD: eq 2.9 keeps gamma* (CD/CL) and divides v* by sqrt(k)."""
    from glidecore.aero.transform import TransformedCoefficients
    from glidecore.analysis.equilibria import equilibria
    from glidecore.species import coefficients_of

    c = coefficients_of("snake")
    k = 1.7
    for p in (0.0, math.radians(5.0)):
        a, b = equilibria(c, p), equilibria(TransformedCoefficients(c, k, k), p)
        assert [e.gamma for e in a] == pytest.approx([e.gamma for e in b], abs=1e-10)
        assert [e.v / math.sqrt(k) for e in a] == pytest.approx([e.v for e in b], rel=1e-10)


def test_sweep_file_errors_name_the_entry(tmp_path):
    with pytest.raises(DataFileError, match="pitch_deg is required"):
        parse_sweep('[sweep]\nspecies = ["snake"]\n')
    with pytest.raises(DataFileError, match="cd_scale must be positive"):
        parse_sweep('[sweep]\nspecies = ["snake"]\npitch_deg = [0]\ncd_scale = [0.0]\n')
    with pytest.raises(DataFileError, match="unknown key"):
        parse_sweep('[sweep]\nspecies = ["snake"]\npitch_deg = [0]\nspeed = 3\n')
    with pytest.raises(DataFileError, match="within \\+-90"):
        parse_sweep('[sweep]\nspecies = ["snake"]\npitch_deg = [100]\n')
    with pytest.raises(DataFileError, match="unknown output"):
        parse_sweep('[sweep]\nspecies = ["snake"]\npitch_deg = [0]\noutputs = ["everything"]\n')
    with pytest.raises(ParameterError, match="does not exist"):
        load_sweep(tmp_path / "none.toml")


@pytest.mark.slow
def test_rows_hold_glide_equilibria_and_the_store_opens_in_one_call(tmp_path):
    from glidecore.analysis.equilibria import equilibria
    from glidecore.species import coefficients_of

    r = run_sweep(parse_sweep(SWEEP), tmp_path / "out", executor="serial")
    assert r == {"out": str(tmp_path / "out"), "tasks": 8, "computed": 8, "reused": 0, "failed": 0}
    df = open_sweep(tmp_path / "out")
    assert len(df) == 8 * 3 * 2 and list(df.index.names) == ["species", "cl_scale", "cd_scale", "alpha_shift_deg",
                                                              "pitch_deg", "launch"]
    row = df.loc[("squirrel", 1.0, 1.0, 0.0, 2.0, 0)]
    want = [e for e in equilibria(coefficients_of("squirrel"), math.radians(2.0))]
    stable = sorted(e.gamma for e in want if e.type.startswith("stable"))
    assert row["n_equilibria"] == len(want)
    assert row["stable_gamma_deg"] == pytest.approx(math.degrees(stable[0]), abs=1e-12)
    assert json.loads(row["folds_deg"]) == pytest.approx([2.0207, -3.3628, 0.9554], abs=1e-3)
    ds = df.to_xarray()
    assert dict(ds.sizes) == {"species": 2, "cl_scale": 2, "cd_scale": 1, "alpha_shift_deg": 2, "pitch_deg": 3,
                              "launch": 2}
    # constant coefficients: no folds, the same equilibrium at every pitch and shift
    c = df.xs("constant", level="species")
    assert (c["n_folds"] == 0).all() and c["stable_gamma_deg"].nunique() == 2  # one per cl_scale


@pytest.mark.slow
def test_an_interrupted_sweep_keeps_its_finished_tasks_and_a_rerun_computes_only_the_rest(tmp_path, monkeypatch):
    from glidecore.analysis import sweep as sw

    spec = parse_sweep(SWEEP)
    real, calls = sw._rows, []

    def flaky(task, settings):
        calls.append(task)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(task, settings)

    monkeypatch.setattr(sw, "_rows", flaky)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "out", executor="serial")
    assert len(list((tmp_path / "out").glob("part-*.parquet"))) == 2
    monkeypatch.setattr(sw, "_rows", real)
    r = run_sweep(spec, tmp_path / "out", executor="serial")
    assert (r["computed"], r["reused"]) == (6, 2)


@pytest.mark.slow
def test_a_user_transform_from_a_python_file(tmp_path):
    f = tmp_path / "curves.py"
    f.write_text("def boost(alpha, cl, cd, value):\n    return cl * (1 + value), cd\n")
    (tmp_path / "s.toml").write_text('[sweep]\nspecies = ["snake"]\npitch_deg = [0.0, 5.0]\n'
                                     'user = {function = "curves.py:boost", values = [0.0, 0.2]}\n'
                                     'outputs = ["equilibria", "critical"]\n')
    run_sweep(load_sweep(tmp_path / "s.toml"), tmp_path / "out", executor="serial")
    df = open_sweep(tmp_path / "out")
    assert "user_value" in df.index.names and len(df) == 4
    # value 0 reproduces the species within the interpolation of the 0.05-deg grid
    from glidecore.analysis.equilibria import equilibria
    from glidecore.species import coefficients_of

    g0 = sorted(e.gamma for e in equilibria(coefficients_of("snake"), 0.0) if e.type.startswith("stable"))[0]
    assert df.loc[("snake", 1.0, 1.0, 0.0, 0.0, 0.0), "stable_gamma_deg"] == pytest.approx(math.degrees(g0), abs=1e-3)
    bad = tmp_path / "bad.py"
    bad.write_text("def neg(alpha, cl, cd, value):\n    return cl, -cd\n")
    (tmp_path / "b.toml").write_text('[sweep]\nspecies = ["snake"]\npitch_deg = [0.0]\n'
                                     'user = {function = "bad.py:neg", values = [1.0]}\n')
    r = run_sweep(load_sweep(tmp_path / "b.toml"), tmp_path / "bad_out", executor="serial")
    assert r["failed"] == 1
    with pytest.raises(ParameterError, match="not a sweep folder"):
        open_sweep(tmp_path / "nothing")


@pytest.mark.slow
def test_serial_and_dask_write_the_same_store(tmp_path):
    pytest.importorskip("dask.distributed")
    spec = parse_sweep(SWEEP.replace('["squirrel", "constant"]', '["constant"]'))
    run_sweep(spec, tmp_path / "a", executor="serial")
    run_sweep(spec, tmp_path / "b", executor="dask", workers=2)
    a, b = open_sweep(tmp_path / "a"), open_sweep(tmp_path / "b")
    assert a.equals(b)


def test_cli_sweep(cli, tmp_path):
    (tmp_path / "s.toml").write_text('[sweep]\nspecies = "constant"\npitch_deg = [0.0, 1.0]\n')
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out", "--serial", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["tasks"] == 1
    r = cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out", "--serial")
    assert r.returncode == 0 and "1 already in" in r.stdout and "open_sweep" in r.stdout
    r = cli("sweep", tmp_path / "missing.toml")
    assert r.returncode == 2 and "does not exist" in r.stderr
