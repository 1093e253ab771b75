"""The FMI 2 co-simulation FMU of a Reynolds family (issue 33): built from the family's exact tables and size, valid
(fmpy.validation), and in fmpy.simulate_fmu equal to the library's glide (simulate_family) to 1e-8 at a constant
pitch and with a pitch input table, in SI and rescaled units; a family of identical members gives the species
FMU's outputs to 1e-10; its model file is checked as untrusted input."""

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from glidecore import load_species_file
from glidecore.aero.reynolds import ReynoldsFamily
from glidecore.analysis.reynolds import family_of, reynolds_equilibria
from glidecore.analysis.reynolds_glide import GliderSize, simulate_family
from glidecore.errors import OutputError, ParameterError
from glidecore.fmu import build_fmu
from glidecore.fmu.family import build_family_fmu, family_script, family_spec
from glidecore.runtime.core import StepFailed
from glidecore.runtime.reynolds import MAX_MEMBERS, ReynoldsFmuModel, ReynoldsTables, check_size, tables_digest

HERE = Path(__file__).parent / "data" / "solver_polars"
SIZE = GliderSize(0.1, 0.0148, 0.1)  # Re* 6.98e4 in the sd7003 family's 6e4..2e5
SC = SIZE.scales
STATES = ("x", "z", "vx", "vz")


@pytest.fixture(scope="module")
def sd7003():
    return family_of(HERE / "family")


@pytest.fixture(scope="module")
def fmu(sd7003, tmp_path_factory):
    return build_family_fmu(sd7003, SIZE, tmp_path_factory.mktemp("family_fmu"))


def _launch_si(fam, pitch_deg, factor):
    e = reynolds_equilibria(fam, np.deg2rad(pitch_deg), SIZE.re_star)[0]
    g = np.deg2rad(e.gamma_deg)
    return {"vx0": factor * e.v * np.cos(g) * SC.velocity, "vz0": -factor * e.v * np.sin(g) * SC.velocity}


def _close(run, ref, names=STATES, tol=1e-8):
    """Each state along the way relative to its largest size, and at the end relative to itself."""
    for k in names:
        a, b = np.asarray(run[k]), np.asarray(getattr(ref, k))
        assert np.max(np.abs(a - b)) <= tol * np.max(np.abs(b)), k
        assert abs(a[-1] - b[-1]) <= tol * max(abs(b[-1]), 1e-3 * np.max(np.abs(b))), k


def test_the_family_fmu_validates_and_carries_its_tables_and_size(fmu, sd7003):
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    names = [v.name for v in md.modelVariables]
    assert "reynolds" in names and "pitch" in names and md.coSimulation is not None and md.modelExchange is None
    with zipfile.ZipFile(fmu) as z:
        spec = json.loads(next(z.read(n) for n in z.namelist() if n.endswith("glide_model.json")))
    assert spec["size"] == SIZE.as_dict() and spec["family_sha256"] == tables_digest(spec["family"])
    assert np.exp(spec["family"]["log_re"]) == pytest.approx(sd7003.reynolds, rel=1e-14)
    assert len(spec["family"]["members"]) == 3 and "coefficients" not in spec


def test_constant_pitch_in_fmpy_is_the_librarys_glide(fmu, sd7003):
    start = _launch_si(sd7003, 0.0, 1.25)
    t_end, h = 30.0 * SC.time, 0.25 * SC.time
    r = simulate_fmu(str(fmu), stop_time=t_end, output_interval=h, start_values=start,
                     output=list(STATES) + ["reynolds", "in_range", "cl"])
    ref = simulate_family(sd7003, SIZE, (start["vx0"], start["vz0"]), 0.0, physical=True, t_max=t_end, dt=h)
    assert ref.status == "time_limit" and len(r) == ref.t.size > 100
    np.testing.assert_allclose(r["time"], ref.t, rtol=0, atol=1e-12)
    _close(r, ref)
    assert np.all(r["in_range"])
    np.testing.assert_allclose(r["reynolds"], SIZE.re_per_m_s * ref.v, rtol=1e-8)
    assert np.ptp(r["reynolds"]) > 1e4  # the glide moves through the family's Re range


def test_a_pitch_input_table_in_fmpy_is_the_librarys_glide(fmu, sd7003):
    """A pitch table with steps at communication points (fmpy holds an input over each step): the library's glide
    with the same piecewise-constant pitch agrees to 1e-8."""
    h = 0.25 * SC.time
    t1, t2, t_end = 40 * h, 80 * h, 120 * h
    p0, p1, p2 = np.deg2rad([0.0, -3.0, 1.5])
    table = np.array([(0.0, p0), (t1, p0), (t1, p1), (t2, p1), (t2, p2), (2 * t_end, p2)],
                     dtype=[("time", float), ("pitch", float)])
    start = _launch_si(sd7003, 0.0, 1.1)
    r = simulate_fmu(str(fmu), stop_time=t_end, output_interval=h, start_values=start, input=table,
                     output=list(STATES) + ["alpha", "gamma"])
    pitch = lambda t: p0 if t < t1 else (p1 if t < t2 else p2)  # noqa: E731
    ref = simulate_family(sd7003, SIZE, (start["vx0"], start["vz0"]), pitch, physical=True, t_max=t_end, dt=h,
                          breaks=(t1, t2))
    assert ref.status == "time_limit" and len(r) == ref.t.size
    np.testing.assert_array_equal(ref.t[[40, 80]], [t1, t2])
    _close(r, ref)
    # the input arrived as the library's pitch: fmpy records the outputs at t_i before it sets the input there, so
    # alpha - gamma at t_i is the pitch of the step before
    np.testing.assert_allclose(r["alpha"][1:] - r["gamma"][1:], [pitch(t) for t in ref.t[:-1]], atol=1e-12)


def test_rescaled_units_in_fmpy_are_the_librarys_rescaled_glide(fmu, sd7003):
    e = reynolds_equilibria(sd7003, np.deg2rad(-2.0), SIZE.re_star)[0]
    g = np.deg2rad(e.gamma_deg)
    v0 = (1.2 * e.v * np.cos(g), -1.2 * e.v * np.sin(g))
    r = simulate_fmu(str(fmu), stop_time=20.0, output_interval=0.2, input=np.array(
        [(0.0, np.deg2rad(-2.0)), (100.0, np.deg2rad(-2.0))], dtype=[("time", float), ("pitch", float)]),
        start_values={"rescaled": True, "vx0": v0[0], "vz0": v0[1]}, output=list(STATES))
    ref = simulate_family(sd7003, SIZE, v0, np.deg2rad(-2.0), t_max=20.0, dt=0.2)
    _close(r, ref)


def test_identical_members_give_the_species_fmus_outputs(tmp_path):
    path = HERE / "sd7003_xflr5_661.txt"
    model = load_species_file(path).coefficients()
    fam = ReynoldsFamily([(r, model) for r in (1e2, 1e5, 1e8)], "same")
    mine = build_family_fmu(fam, SIZE, tmp_path)
    theirs = build_fmu(path, 2, tmp_path)
    start = {"mass": SIZE.mass, "area": SIZE.area, "chord": SIZE.chord, "rho": SIZE.rho, "g": SIZE.g,
             "rescaled": False, "vx0": 1.3 * SC.velocity, "vz0": -0.1 * SC.velocity}
    outs = ["x", "z", "vx", "vz", "v", "gamma", "alpha", "ax", "az", "lift", "drag", "cl", "cd", "in_range"]
    table = np.array([(0.0, 0.02), (3.0, 0.02), (3.0, -0.03), (100.0, -0.03)], dtype=[("time", float), ("pitch", float)])
    a = simulate_fmu(str(mine), stop_time=6.0, output_interval=0.05, start_values=start, input=table, output=outs)
    b = simulate_fmu(str(theirs), stop_time=6.0, output_interval=0.05, start_values=start, input=table, output=outs)
    assert len(a) == len(b) > 100
    for k in outs[:-1]:
        assert np.max(np.abs(a[k] - b[k])) <= 1e-10 * max(1.0, np.max(np.abs(b[k]))), k
    assert np.array_equal(a["in_range"], b["in_range"])


def _spec(sd7003):
    return family_spec(sd7003, SIZE)


def test_the_model_file_is_checked_as_untrusted_input(sd7003):
    spec = _spec(sd7003)
    ReynoldsFmuModel(spec)  # as built: loads
    d = spec["family"]
    bad = json.loads(json.dumps(d))
    bad["members"][1]["lift"]["coeffs"][3][0] *= 1.0 + 1e-12
    with pytest.raises(ParameterError, match="SHA-256"):
        ReynoldsTables.from_dict(bad, spec["family_sha256"])
    with pytest.raises(ParameterError, match="SHA-256"):
        ReynoldsFmuModel(dict(spec, family=bad))
    cases = [
        (lambda x: x["members"][0]["drag"]["coeffs"][0].__setitem__(0, float("nan")), "finite"),
        (lambda x: x["members"][0]["lift"]["breaks"].reverse(), "increasing"),
        (lambda x: x["members"][0]["lift"]["coeffs"][0].__setitem__(0, True), "numbers"),
        (lambda x: x["members"][0]["lift"]["coeffs"][0].extend([0.0] * 8), "coefficients"),
        (lambda x: x["members"][0]["lift"]["breaks"].extend([1.0] * 20_001), "breakpoints"),
        (lambda x: x.__setitem__("members", x["members"] * (MAX_MEMBERS // 3 + 1)), "members"),
        (lambda x: x["log_re"].__setitem__(1, x["log_re"][0]), "increasing"),
        (lambda x: x["members"][2].__setitem__("alpha_min", float("inf")), "finite"),
        (lambda x: x["weights"].pop(), "weights"),
        (lambda x: x.__setitem__("extra", 1), "name, log_re"),
    ]
    for change, words in cases:
        x = json.loads(json.dumps(d))
        change(x)
        with pytest.raises(ParameterError, match=words):
            ReynoldsTables.from_dict(x)
    for k, v in (("mu", 0.0), ("mass", float("inf")), ("chord", "0.1"), ("rho", True)):
        with pytest.raises(ParameterError, match=k):
            check_size(dict(spec["size"], **{k: v}))
    with pytest.raises(ParameterError, match="entries"):
        check_size({k: 1.0 for k in ("mass", "area", "chord", "rho", "g")})


def test_a_tampered_fmu_does_not_run(fmu, tmp_path):
    """A changed coefficient in the FMU's model file: instantiation fails on the digest (fmpy raises), and the
    untouched FMU still runs."""
    bad = tmp_path / "tampered.fmu"
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith("glide_model.json"):
                spec = json.loads(data)
                spec["family"]["members"][0]["drag"]["coeffs"][0][-1] += 0.01
                data = json.dumps(spec).encode()
            zout.writestr(item, data)
    with pytest.raises(Exception):
        simulate_fmu(str(bad), stop_time=0.1, output_interval=0.05)
    r = simulate_fmu(str(fmu), stop_time=0.1, output_interval=0.05, output=["vx"])
    assert np.all(np.isfinite(r["vx"]))


def test_the_family_slave_is_the_fmi2_slave_with_its_model(tmp_path, monkeypatch):
    text = family_script(2)
    assert "glide_family.ReynoldsFmuModel(spec, log=self._log)" in text and "core.FmuModel(" not in text
    with pytest.raises(ParameterError, match="FMI 2.0"):
        family_script(3)
    # a template that no longer has the line: the build fails, naming it
    src = tmp_path / "fmu_src"
    src.mkdir()
    from glidecore.fmu import family as fam_mod

    shutil.copy(fam_mod._fmu_src_dir() / "slave_fmi2.py", src / "slave_fmi2.py")
    (src / "slave_fmi2.py").write_text((src / "slave_fmi2.py").read_text().replace("core.FmuModel(", "core.Model("))
    monkeypatch.setattr(fam_mod, "_fmu_src_dir", lambda: src)
    with pytest.raises(OutputError, match="core.FmuModel"):
        family_script(2)


def test_glide_fmu_build_of_a_family_on_the_command_line(cli, tmp_path):
    r = cli("fmu", "build", HERE / "family", "--mass", "0.1", "--area", "0.0148", "--chord", "0.1", "--out", tmp_path,
            "--json")
    assert r.returncode == 0, r.stderr
    (path,) = json.loads(r.stdout)
    assert path.endswith("SD7003_family_fmi2.fmu") and validate_fmu(path) == []
    with zipfile.ZipFile(path) as z:
        spec = json.loads(next(z.read(n) for n in z.namelist() if n.endswith("glide_model.json")))
    assert spec["size"] == SIZE.as_dict()
    r = cli("fmu", "build", HERE / "family", "--out", tmp_path)
    assert r.returncode != 0 and "--mass KG --area M2 --chord M" in r.stderr and len(r.stderr.splitlines()) == 1
    r = cli("fmu", "build", HERE / "family", "--mass", "0.1", "--area", "0.0148", "--chord", "0.1", "--fmi", "3")
    assert r.returncode != 0 and "FMI 2 co-simulation" in r.stderr
    r = cli("fmu", "build", "snake", "--mass", "1", "--out", tmp_path)
    assert r.returncode != 0 and "Reynolds family" in r.stderr
    # a species .toml naming the family: its [physical] mass, area and chord are the size
    from test_reynolds_cli import _family_toml

    toml = _family_toml(tmp_path / "animal")
    r = cli("fmu", "build", toml, "--mu", "1.8e-5", "--out", tmp_path / "toml", "--json")
    assert r.returncode == 0, r.stderr
    (path,) = json.loads(r.stdout)
    assert path.endswith("SD7003_animal_family_fmi2.fmu")
    with zipfile.ZipFile(path) as z:
        spec = json.loads(next(z.read(n) for n in z.namelist() if n.endswith("glide_model.json")))
    assert spec["size"] == pytest.approx({"mass": 0.1, "area": 0.015, "chord": 0.06, "rho": 1.204, "mu": 1.8e-5,
                                          "g": 9.81}, rel=1e-12)


def test_outside_the_reynolds_range_the_fmu_holds_the_curves_and_says_so(fmu, sd7003):
    """A launch above the family's Re: in_range false, reynolds above 2e5, CL and CD those at Re_n; strict refuses."""
    v = 1.2 * sd7003.reynolds[-1] / SIZE.re_per_m_s
    r = simulate_fmu(str(fmu), stop_time=0.2, output_interval=0.1, start_values={"vx0": v, "vz0": -0.1 * v},
                     output=["reynolds", "in_range", "cl", "cd", "alpha"])
    assert not np.any(r["in_range"]) and np.all(r["reynolds"] > sd7003.reynolds[-1])
    cl, cd = sd7003.clcd(r["alpha"], np.full(len(r), sd7003.reynolds[-1]))
    np.testing.assert_allclose(r["cl"], cl, rtol=0, atol=1e-13)
    np.testing.assert_allclose(r["cd"], cd, rtol=0, atol=1e-13)
    spec = family_spec(sd7003, SIZE, overrides={"vx0": v, "vz0": -0.1 * v, "strict": True})
    model = ReynoldsFmuModel(spec)
    with pytest.raises(StepFailed, match="Reynolds number .* outside the family.s data"):
        model.start()
