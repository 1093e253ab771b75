"""glide design: the inverse problem (issue 22). Design files checked like every input; the parametrisation and
the constraints' exact gradients; both shipped examples solved and verified by glide's own analysis of the
written species; an infeasible design that names what cannot be met; robustness; the switch scenario in fmpy
and libcosim; the command line."""

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glidecore.design import output as O
from glidecore.design.curves import CorrectionBasis, DesignedCoefficients, PlateCoefficients, curve_change
from glidecore.design.solve import infeasibility, prepare, solve, solve_start, violations
from glidecore.design.spec import example, examples, parse_design
from glidecore.design.verify import all_met, saddle_pitches, verify
from glidecore.errors import DataFileError, GlideError
from glidecore.species import get_species, load_species_file
from wheel_env import clean_env, install_wheel

REPO = Path(__file__).resolve().parent.parent


# --- the command line (registered in glidecore.cli.main; registered here too until it is) ---------------------
@pytest.fixture
def glide(cli, monkeypatch):
    """``glide ARGS`` in this process (the ``cli`` fixture) with ``glide design`` registered."""
    import importlib

    from glidecore.cli import design as D

    M = importlib.import_module("glidecore.cli.main")

    orig = M.build_parser

    def build():
        p = orig()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        if "design" not in sub.choices:
            D.add_parsers(sub)
        return p

    monkeypatch.setattr(M, "build_parser", build)
    return cli


# --- shared solutions (one start each) -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def squirrel(tmp_path_factory):
    """The squirrel example solved from one start, written as a species and loaded back."""
    spec = example("squirrel_switch")
    sol = solve(spec, starts=1)
    folder = tmp_path_factory.mktemp("squirrel_switch")
    path = O.write_species(folder, spec, sol.model(spec.name), get_species("squirrel"), ["a test"])
    return spec, sol, path, load_species_file(path)


@pytest.fixture(scope="module")
def snake(tmp_path_factory):
    spec = example("snake_takeoff")
    sol = solve(spec, starts=1)
    folder = tmp_path_factory.mktemp("snake_takeoff")
    path = O.write_species(folder, spec, sol.model(spec.name), get_species("snake"), [])
    return spec, sol, path, load_species_file(path)


# --- design files ----------------------------------------------------------------------------------------------
MINIMAL = """name = "g1"
[base]
species = "squirrel"
[[target]]
kind = "equilibrium"
pitch_deg = 0.0
gamma_deg = 22.0
type = "stable node"
"""


def test_examples_ship_and_parse():
    ex = examples()
    assert set(ex) == {"squirrel_switch", "snake_takeoff"}
    s = example("squirrel_switch")
    kinds = [t.kind for t in s.targets]
    assert kinds == ["equilibrium", "equilibrium", "bistable"]
    assert s.target("switch").values["pitch_deg"] == (1.0, 3.0)
    assert s.target("focus").values["type"] == "stable focus"
    n = example("snake_takeoff")
    assert {t.kind for t in n.targets} == {"equilibrium", "no_saddle", "basin"}
    assert n.sha256 == __import__("hashlib").sha256(ex["snake_takeoff"].encode()).hexdigest()


@pytest.mark.parametrize("edit, message", [
    ("name = 'x/../y'", "name 'x/../y' is not a valid name"),
    ("colour = 3", "the design has unknown key(s) ['colour']"),
    ("[curves]\ndegree = 4", "[curves] degree must be 3 (C2) or 5 (C4)"),
    ("[limits]\ncl_change = -1", "[limits] cl_change must be positive"),
    ("[limits]\ncl_change = 0.1\ncl_change_relative = 0.1", "give cl_change (absolute) or cl_change_relative"),
    ("[solve]\nstarts = 2.5", "[solve] starts must be a whole number"),
    ("[solve]\nmethod = 'BFGS'", "[solve] method must be one of"),
    ("[objective]\nkind = 'margin'", "needs [limits] on the change of both curves"),
    ("[scenario]\nhosts = ['fmpy', 'other']", "[scenario] hosts must be"),
])
def test_bad_design_files_name_the_key(edit, message, tmp_path):
    text = MINIMAL.replace('name = "g1"\n', "") if edit.startswith("name") else MINIMAL
    if edit.startswith("["):  # a table goes after the targets
        text = text + edit + "\n"
    else:
        text = edit + "\n" + text
    f = tmp_path / "d.toml"
    f.write_text(text)
    with pytest.raises(DataFileError) as e:
        parse_design(text, f)
    assert str(f) in str(e.value) and message in str(e.value), str(e.value)


@pytest.mark.parametrize("target, message", [
    ("kind = 'equilibrium'\npitch_deg = 0\ngamma_deg = 20", "needs ['type']"),
    ("kind = 'equilibrium'\npitch_deg = 0\ngamma_deg = 20\ntype = 'spiral'", "type must be one of"),
    ("kind = 'equilibrium'\npitch_deg = 0\ngamma_deg = 20\ntype = 'saddle'\nmax_real = -0.1", "applies to stable"),
    ("kind = 'bistable'\npitch_deg = [3, 1]", "low < high"),
    ("kind = 'bistable'\npitch_deg = [1, 3]\nlower_from_deg = 2", "lower_from_deg (2) must be at most"),
    ("kind = 'hopf'\npitch_deg = [0, 2]\ncount = 0\ncriticality = 'subcritical'", "criticality needs count = 1"),
    ("kind = 'basin'\npitch_deg = 0", "needs ['fraction_min']"),
    ("kind = 'sensitivity'\npitch_deg = [0, 2]\ngamma_deg = 20", "needs min or max"),
    ("kind = 'wish'", "kind must be one of"),
    ("kind = 'no_saddle'\npitch_deg = [0, 1]\nname = 'a b'", "name 'a b' is not a valid name"),
])
def test_bad_targets(target, message, tmp_path):
    text = 'name = "g"\n[base]\nspecies = "snake"\n[[target]]\n' + target + "\n"
    with pytest.raises(DataFileError) as e:
        parse_design(text, tmp_path / "t.toml")
    assert message in str(e.value), str(e.value)


def test_base_is_resolved_and_bounded(tmp_path):
    (tmp_path / "poly.csv").write_text("alpha_deg,cl,cd\n" + "\n".join(
        f"{a},{0.04 * a},{0.1 + 0.0005 * a * a}" for a in range(-10, 51, 2)) + "\n")
    d = tmp_path / "sub"
    d.mkdir()
    text = MINIMAL.replace('species = "squirrel"', 'species = "../poly.csv"')
    (d / "d.toml").write_text(text)
    from glidecore.design.spec import load_design
    from glidecore.design.solve import DesignError, base_model

    spec = load_design(d / "d.toml")
    base, sp = base_model(spec)
    assert sp.id == "poly" and math.isclose(base.alpha_max, math.radians(50.0))
    bad = parse_design(MINIMAL.replace('species = "squirrel"', 'species = "squirrel"\nrange_deg = [-30, 50]'), "x.toml")
    with pytest.raises(DesignError, match="leaves the base's valid range"):
        base_model(bad)
    with pytest.raises(DataFileError, match="not a registered species id"):
        parse_design(MINIMAL.replace("squirrel", "squirel"), "x.toml")


def test_work_is_bounded():
    spec = parse_design(MINIMAL + "[solve]\nstarts = 2000\n", "x.toml")
    with pytest.raises(GlideError, match="design starts .*more than the limit of 1,000"):
        prepare(spec)
    spec = parse_design(MINIMAL + "[curves]\nknot_spacing_deg = 0.5\n[limits]\nstep_deg = 0.05\n", "x.toml")
    prepare(spec)  # 2 x 165 variables, within the limits
    spec = parse_design(MINIMAL + "[solve]\nstarts = 1000\nmax_iterations = 5000\n", "x.toml")
    with pytest.raises(GlideError, match="solver iterations"):
        prepare(spec)


# --- the parametrisation and the constraints --------------------------------------------------------------------
def test_basis_is_a_smooth_partition_of_unity():
    b = CorrectionBasis(math.radians(-10), math.radians(60), math.radians(5), 5)
    a = np.linspace(b.lo, b.hi, 997)
    M = b.matrix(a)
    assert np.allclose(M.sum(axis=1), 1.0, atol=1e-12) and M.min() >= -1e-14
    G = b.gram(0)
    from scipy.integrate import quad

    i, j = 3, 4
    ref = quad(lambda x: b.matrix([x])[0, i] * b.matrix([x])[0, j], b.lo, b.hi, limit=200)[0]
    assert math.isclose(G[i, j], ref, rel_tol=1e-8)
    base = get_species("squirrel").coefficients()
    rng = np.random.default_rng(1)
    bb = CorrectionBasis(base.alpha_min, base.alpha_max, math.radians(5), 5)
    m = DesignedCoefficients(base, bb, 0.05 * rng.standard_normal(bb.size), 0.01 * rng.standard_normal(bb.size))
    x, h = math.radians(27.3), 1e-5
    for nu in range(3):  # derivatives of the corrected curves against central differences
        num = (m.cl(x + h, nu) - m.cl(x - h, nu)) / (2 * h)
        assert math.isclose(m.cl(x, nu + 1), num, rel_tol=1e-6, abs_tol=1e-6)
    p = PlateCoefficients(1.1, 0.05, -0.2, 1.0)
    for nu in range(3):
        num = (p.cd(0.4 + h, nu) - p.cd(0.4 - h, nu)) / (2 * h)
        assert math.isclose(p.cd(0.4, nu + 1), num, rel_tol=1e-6)


@pytest.mark.parametrize("name", ["squirrel_switch", "snake_takeoff"])
def test_gradients_are_exact(name):
    """Every row's Jacobian (complex steps and the chain rule through moving angles) against central differences."""
    P = prepare(example(name))
    rng = np.random.default_rng(0)
    x = P.guess() + np.r_[0.02 * rng.standard_normal(2 * P.n), np.zeros(len(P.extras))]
    ev, eJ, iv, iJ = P.constraints(x)
    h = 1e-6
    for k in rng.choice(P.size, 8, replace=False).tolist() + list(range(2 * P.n, P.size)):
        d = np.zeros(P.size)
        d[k] = h
        ep, _, ip, _ = P.constraints(x + d, jac=False)
        em, _, im, _ = P.constraints(x - d, jac=False)
        for num, ana in (((ep - em) / (2 * h), eJ[:, k]), ((ip - im) / (2 * h), iJ[:, k])):
            assert np.allclose(num, ana, rtol=1e-4, atol=1e-5 * max(1.0, np.max(np.abs(ana)))), k


def test_smooth_max_never_exceeds_the_maximum():
    from glidecore.design.targets import _smax, _smin

    rng = np.random.default_rng(3)
    u = rng.normal(size=(3, 1000))
    assert np.all(_smax(*u) <= np.max(u, axis=0) + 1e-15)
    assert np.all(_smin(*u) <= np.min(u, axis=0) + 1e-15)


# --- the squirrel example: a switch between two designed glides ---------------------------------------------
def test_squirrel_example_is_met_by_glides_own_analysis(squirrel):
    spec, sol, path, sp = squirrel
    assert sol.best is not None and sol.best.feasible
    written = sp.coefficients()
    rows = verify(spec, written, get_species("squirrel").coefficients())
    assert all_met(rows), O.as_table(rows)
    from glidecore import critical_points, equilibria

    e0 = equilibria(written, 0.0)
    node = min(e0, key=lambda e: abs(math.degrees(e.gamma) - 20))
    assert node.type == "stable node" and abs(math.degrees(node.gamma) - 20) < 1e-4
    e4 = equilibria(written, math.radians(4))
    focus = min(e4, key=lambda e: abs(math.degrees(e.gamma) - 35))
    assert focus.type == "stable focus" and abs(math.degrees(focus.gamma) - 35) < 1e-3
    folds = critical_points(written).folds
    assert any(f.kind == "max pitch" and abs(math.degrees(f.pitch) - 3) < 1e-3 for f in folds)
    assert any(f.kind == "min pitch" and abs(math.degrees(f.pitch) - 1) < 1e-3 for f in folds)
    for p in (1.2, 2.0, 2.8):  # both stable inside the window
        assert sum(e.type.startswith("stable") for e in equilibria(written, math.radians(p))) >= 2
    # the written curves are the optimiser's (an interpolant of them) and differ from the base by the change
    designed = sol.model()
    a = np.linspace(written.alpha_min, written.alpha_max, 777)
    assert np.max(np.abs(written.cl(a) - designed.cl(a))) < 1e-6  # interpolation error at 0.25 deg
    ch = curve_change(get_species("squirrel").coefficients(), written)
    assert 0.01 < ch["cl_max_abs"] <= 0.4 and ch["cd_max_relative"] <= 0.5


def test_the_written_species_is_an_ordinary_species(squirrel, glide, tmp_path):
    spec, sol, path, sp = squirrel
    text = path.read_text()
    assert text.startswith("# A glider designed by `glide design`") and f"sha256 {spec.sha256}" in text
    assert "[physical]" in text and 'smoothing = "interpolate"' in text
    assert (path.parent / "design.toml").read_text() == spec.text
    r = glide("equilibria", path, "--pitch", "4", "--json")
    assert r.returncode == 0, r.stderr
    eqs = json.loads(r.stdout)["equilibria"] if isinstance(json.loads(r.stdout), dict) else json.loads(r.stdout)
    assert any(abs(e["gamma_deg"] - 35) < 1e-3 and e["type"] == "stable focus" for e in eqs)
    r = glide("bifurcation", path, "--json")
    assert r.returncode == 0 and len(json.loads(r.stdout)["folds"]) >= 2
    r = glide("coefficients", path, "--json")
    assert r.returncode == 0, r.stderr
    assert "warning" not in r.stderr  # the interpolating fit keeps max L/D


def test_no_saddle_and_basin_of_the_snake(snake):
    spec, sol, path, sp = snake
    w = sp.coefficients()
    base = get_species("snake").coefficients()
    assert any(lo <= 1.0 and hi >= 0.0 for lo, hi in saddle_pitches(base))  # the base has saddles at 0.55-1 deg
    assert not any(lo <= 1.0 and hi >= 0.0 for lo, hi in saddle_pitches(w))
    rows = verify(spec, w, base)
    assert all_met(rows), O.as_table(rows)
    basin = next(r for r in rows if r.target == "launches")
    assert basin.value >= 0.7
    from glidecore.design.verify import basin_fraction

    assert basin_fraction(base, spec.target("launches"))[0] < 0.7  # the base misses it: the saddles block
    ch = curve_change(base, w)
    assert ch["cl_max_abs"] < 0.05 and ch["cd_max_relative"] < 0.03  # the smallest change is small


def test_starts_are_reproducible_and_solved_the_same_way():
    spec = example("snake_takeoff")
    P = prepare(spec)
    a, b = solve_start(P, 1, 7), solve_start(P, 1, 7)
    assert np.array_equal(a.x, b.x) and a.feasible
    c = solve_start(P, 2, 7)
    assert not np.array_equal(c.x, a.x) and abs(c.change - a.change) < 1e-6  # another start, the same optimum


# --- infeasible designs ------------------------------------------------------------------------------------------
INFEASIBLE = """name = "too_flat"
description = "a 12 deg glide from squirrel curves whose L/D may not pass 3"
[base]
species = "squirrel"
[limits]
cl_change = 0.2
cd_change_relative = 0.3
max_ld = 3.0
[[target]]
name = "flat"
kind = "equilibrium"
pitch_deg = 0.0
gamma_deg = 12.0
type = "stable node"
[solve]
starts = 1
max_iterations = 100
"""


def test_an_infeasible_design_is_proved_and_names_the_conflicting_rows(glide, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(INFEASIBLE)
    out = tmp_path / "out"
    (out / "too_flat").mkdir(parents=True)
    (out / "too_flat" / "too_flat_design.json").write_text("{}")  # a previous success of this design
    (out / "too_flat" / "too_flat.toml").write_text("id = 'too_flat'\n")
    r = glide("design", f, "--out", out, "--serial", "--skip", "robustness")
    assert r.returncode == 4, r.stderr  # proved infeasible
    assert "is infeasible" in r.stderr and "cannot be met (proved)" in r.stderr
    # the irreducible subset: the glide angle's equality, L/D <= 3 and the change of CL, all at 12 deg
    assert "flat: glide angle 12 deg" in r.stderr and "limit max_ld" in r.stderr
    assert sorted(p.name for p in (out / "too_flat").iterdir()) == ["too_flat_FAILED.json"]
    d = json.loads((out / "too_flat" / "too_flat_FAILED.json").read_text())
    assert d["status"] == "infeasible" and d["infeasible"]["verdict"] == "infeasible"
    cert = d["infeasible"]["certificate"]
    assert cert["kind"] == "linear" and cert["smallest_violation"] > 1e-4
    assert {x["group"] for x in cert["rows"]} >= {"flat", "limit max_ld"}
    assert not list(out.glob(".*staging*"))
    r = glide("design", f, "--serial", "--json", "--skip", "robustness")
    assert r.returncode == 4
    assert json.loads(r.stdout)["status"] == "infeasible"


def test_output_folder_of_someone_else_is_refused(glide, tmp_path):
    f = tmp_path / "d.toml"
    f.write_text(MINIMAL)
    (tmp_path / "out" / "g1").mkdir(parents=True)
    (tmp_path / "out" / "g1" / "mine.txt").write_text("keep")
    r = glide("design", f, "--out", tmp_path / "out", "--serial")
    assert r.returncode == 2 and "was not made by glide design" in r.stderr
    assert (tmp_path / "out" / "g1" / "mine.txt").read_text() == "keep"


# --- robustness, the switch, the command line ---------------------------------------------------------------
@pytest.mark.slow
def test_robustness_frequencies(squirrel):
    from glidecore.design.verify import robustness, smooth_noise

    spec, sol, path, sp = squirrel
    z = smooth_noise(np.linspace(-20, 60, 321), 400, 8.0, np.random.default_rng(0))
    assert abs(np.mean(np.std(z, axis=0)) - 1.0) < 0.1 and np.max(np.abs(np.diff(z, axis=1))) < 0.2  # smooth
    r = robustness(spec, sp, samples=6, size=0.005)
    assert r["succeeded"] == 6 and {t["target"] for t in r["targets"]} == {"node", "focus", "switch"}
    for t in r["targets"]:
        assert 0.0 <= t["frequency"] <= t["survives"] <= 1.0
    node = next(t for t in r["targets"] if t["target"] == "node")
    lo, hi = node["intervals_5_95"]["equilibrium at pitch 0 deg"]
    assert lo < 20.0 < hi and hi - lo < 1.0


@pytest.mark.slow
def test_switch_scenario_on_the_native_fmu_in_fmpy_and_libcosim(squirrel, tmp_path):
    from glidecore.design.switch import run_switch, scenario_text, states
    from glidecore.scenarios.spec import parse_scenario

    spec, sol, path, sp = squirrel
    res = run_switch(spec, path, sp.coefficients(), folder=tmp_path / "fmu", kinds=("native",))
    assert [r.host for r in res] == ["fmpy", "libcosim"]
    for r in res:
        assert r.passed, (r.host, r.note, r.measured)
        m = r.measured
        assert abs(m["gamma_before_step_down_deg"] - 35.0) < 0.05 and abs(m["gamma_end_deg"] - 20.0) < 0.05
        assert 3.0 <= m["ramp_switch_up_at_pitch_deg"] < 3.5 and 0.5 < m["ramp_switch_down_at_pitch_deg"] <= 1.0
        assert 0 < m["settling_time_up"] < 40 and 0 < m["settling_time_down"] < 40
    a, b = states(spec, sp.coefficients())
    sc = parse_scenario(scenario_text(spec, str(path), a, b), "switch.toml")  # an ordinary scenario file
    assert sc.pitch.deg == (0.0, 4.0, 0.0) and sc.hosts == ("fmpy", "libcosim")


def test_examples_are_listed(glide):
    r = glide("design", "--examples")
    assert r.returncode == 0
    assert "squirrel_switch" in r.stdout and "snake_takeoff" in r.stdout
    r = glide("design", "--examples", "--json")
    rows = json.loads(r.stdout)
    assert {x["name"] for x in rows} == {"squirrel_switch", "snake_takeoff"}
    r = glide("design", "snake_takeoff", "--show")
    assert r.stdout == examples()["snake_takeoff"]
    r = glide("design", "--serial", "--workers", "2", "snake_takeoff")
    assert r.returncode == 2 and "--workers" in r.stderr


@pytest.mark.slow
def test_design_without_out_writes_nothing(glide, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = glide("design", "snake_takeoff", "--serial", "--starts", "1", "--skip", "robustness", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "met" and all(v["met"] for v in d["verification"]) and d["files"] == []
    assert {"evaluations_per_second", "chosen_start", "rows"} <= set(d["solver"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_squirrel_example_end_to_end(glide, tmp_path, monkeypatch):
    """The whole pipeline with --out: species, provenance, FMUs, the switch on the Python and native FMUs in fmpy
    and libcosim, the report pages (about 3 minutes)."""
    out = tmp_path / "out"
    r = glide("design", "squirrel_switch", "--out", out, "--serial", "--starts", "2", "--robustness", "8")
    assert r.returncode == 0, r.stderr
    d = out / "squirrel_switch"
    names = {p.name for p in d.iterdir()}
    assert {"squirrel_switch.toml", "squirrel_switch.csv", "design.toml", "squirrel_switch_design.json",
            "squirrel_switch_design.html", "fmus", "scenarios", "report", "figures"} <= names
    assert {p.name for p in (d / "fmus").iterdir()} == {f"squirrel_switch_{k}.fmu" for k in
                                                        ("fmi2", "fmi3", "native_fmi2", "native_fmi3")}
    j = json.loads((d / "squirrel_switch_design.json").read_text())
    assert j["status"] == "met" and len(j["switch"]) == 4 and all(s["passed"] for s in j["switch"])
    assert (d / "report" / "squirrel_switch.html").is_file()
    html = (d / "squirrel_switch_design.html").read_text()
    assert "Targets: wanted and achieved" in html and "class=\"no\"" not in html
    # the generated scenario is an ordinary scenario file; it names its species relative to the output folder
    monkeypatch.chdir(d)
    r = glide("scenarios", "run", "scenarios/switch_squirrel_switch.toml", "--out", tmp_path / "runs")
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.slow
@pytest.mark.wheel
def test_examples_from_the_wheel(tmp_path):
    """The examples are package data: from a wheel installed in a fresh environment, in another folder (the
    environment borrows the test environment's third-party packages, as in test_package)."""
    w = install_wheel(tmp_path)
    names, py = w.names, w.python
    for needed in ("glidecore/design/spec.py", "glidecore/design/examples/squirrel_switch.toml",
                   "glidecore/design/examples/snake_takeoff.toml", "glidecore/cli/design.py"):
        assert needed in names, f"{needed} is not in the wheel: add glidecore.design to pyproject's packages and " \
                                "its examples/*.toml to package-data"
    env = clean_env(GLIDE_CACHE=str(tmp_path / "cache"))
    code = ("from glidecore.design.run import run_design\n"
            "from glidecore.design.spec import examples\n"
            "for name in sorted(examples()):\n"
            "    r = run_design(name, skip=('robustness', 'switch'), starts=1)\n"
            "    print(name, r.status)\n")
    p = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["snake_takeoff", "met", "squirrel_switch", "met"]


@pytest.mark.slow
def test_dask_gives_the_serial_result():
    spec = example("snake_takeoff")
    P = prepare(spec)
    a = solve(spec, P, "serial", starts=2)
    b = solve(spec, P, "dask", workers=2, starts=2)
    assert [s.index for s in b.starts] == [0, 1]
    for s, t in zip(a.starts, b.starts):
        assert np.allclose(s.x, t.x, rtol=0, atol=1e-9) and s.feasible == t.feasible


# --- every kind of target and objective, each on a small design from one start ------------------------------
KINDS = {
    "sensitivity": ('species = "squirrel"', '[limits]\ncl_change = 0.2\ncd_change_relative = 0.3\n'
                    '[[target]]\nname = "flat"\nkind = "sensitivity"\npitch_deg = [-4.0, -1.0]\ngamma_deg = 21.0\n'
                    'max = 0.3\nmin = -0.3\n'),
    "no_hopf": ('species = "kinematic_squirrel"', '[[target]]\nname = "quiet"\nkind = "hopf"\npitch_deg = [-1.5, 0.0]\n'
                'count = 0\n'),
    "supercritical": ('species = "kinematic_squirrel"', '[[target]]\nname = "cycle"\nkind = "hopf"\n'
                      'pitch_deg = [-1.5, 0.0]\ncriticality = "supercritical"\n'),
    "margin": ('species = "squirrel"', '[limits]\ncl_change = 0.1\ncd_change_relative = 0.1\n[[target]]\nname = "node"\n'
               'kind = "equilibrium"\npitch_deg = 0.0\ngamma_deg = 22.8\ntype = "stable node"\n'
               '[objective]\nkind = "margin"\n'),
    "alone": ('species = "snake"', '[limits]\ncl_change_relative = 0.2\ncd_change_relative = 0.2\n[[target]]\n'
              'name = "only"\nkind = "equilibrium"\npitch_deg = 1.0\ngamma_deg = 28.15\ntype = "stable node"\n'
              'alone = true\n'),
    "damping": ('species = "squirrel"', '[limits]\ncl_change = 0.3\ncd_change_relative = 0.3\n[[target]]\nname = "spiral"\n'
                'kind = "equilibrium"\npitch_deg = -3.0\ngamma_deg = 42.0\ntype = "stable focus"\ndamping = [0.3, 0.5]\n'
                'max_real = -0.1\n'),
}


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_each_kind_of_target_is_designed_and_verified(kind):
    base, body = KINDS[kind]
    spec = parse_design(f'name = "k"\n[base]\n{base}\n{body}[solve]\nstarts = 1\n', f"{kind}.toml")
    sol = solve(spec)
    assert sol.best is not None, infeasibility(sol).lines()
    from glidecore.design.solve import base_model

    b, _ = base_model(spec)
    before = verify(spec, b, b)
    assert not all_met(before) or kind == "margin"  # the base misses the target (the margin: it has some)
    rows = verify(spec, sol.model(), b)
    assert all_met(rows), O.as_table(rows)
    if kind == "margin":
        m = next(e for e in sol.problem.extras if e.name == "margin")
        assert sol.best.x[2 * sol.problem.n + sol.problem.extras.index(m)] > 0.5


@pytest.mark.slow
def test_the_actuation_objective_narrows_the_window():
    spec = example("squirrel_switch")
    text = spec.text.replace("[solve]", '[objective]\nkind = "actuation"\nmin_width_deg = 0.5\n\n[solve]')
    spec = parse_design(text, "act.toml")
    sol = solve(spec, starts=1)
    rows = verify(spec, sol.model(), get_species("squirrel").coefficients())
    assert all_met(rows), O.as_table(rows)
    w = next(r for r in rows if r.what.startswith("the window between the folds"))
    assert abs(w.value - 0.5) < 1e-3


def test_free_text_cannot_break_the_written_species(tmp_path):
    """A design's description reaches the species file only escaped (a TOML string, comment lines)."""
    text = MINIMAL.replace('name = "g1"\n', 'name = "g1"\ndescription = """a "quoted" \\\\ backslash\n'
                                            'id = "evil"\n[data]\nconstant = [1, 1]"""\n')
    spec = parse_design(text, tmp_path / "d.toml")
    assert 'id = "evil"' in spec.description
    base = get_species("squirrel").coefficients()
    bb = CorrectionBasis(base.alpha_min, base.alpha_max, math.radians(5), 5)
    m = DesignedCoefficients(base, bb, np.zeros(bb.size), np.zeros(bb.size), "g1")
    path = O.write_species(tmp_path / "out", spec, m, None, [spec.description])
    sp = load_species_file(path)
    assert sp.id == "g1" and sp.recipe.files == ("g1.csv",) and 'id = "evil"' in sp.note
    a = np.linspace(base.alpha_min, base.alpha_max, 333)
    assert np.max(np.abs(sp.coefficients().cl(a) - base.cl(a))) < 1e-6


def test_the_species_analysed_is_the_one_the_written_file_gives(tmp_path):
    """glide design keeps the designed species in memory (no write-then-read, issue 35): the Species made in
    memory equals the one loading the written file gives, field for field, and its fitted curves equal the
    loaded ones to the last bit, with a designed correction (not zero) and a base with physical sizes."""
    spec = example("squirrel_switch")
    base_sp = get_species("squirrel")
    base = base_sp.coefficients()
    lo, hi = base.alpha_range
    bb = CorrectionBasis(lo + 0.05, hi - 0.05, math.radians(spec.curves["knot_spacing_deg"]), spec.curves["degree"])
    rng = np.random.default_rng(35)
    m = DesignedCoefficients(base, bb, 0.02 * rng.standard_normal(bb.size), 0.002 * rng.standard_normal(bb.size),
                             spec.name)
    folder = tmp_path / "out"
    folder.mkdir()
    in_memory = O.designed_species(folder / f"{spec.name}.toml", spec, m, base_sp)
    assert not (folder / f"{spec.name}.csv").exists() and not (folder / f"{spec.name}.toml").exists()
    path = O.write_species(folder, spec, m, base_sp, ["a test"])
    loaded = load_species_file(path)
    assert in_memory == loaded and in_memory.physical is not None
    a = np.linspace(*loaded.coefficients().alpha_range, 1001)
    for nu in range(4):
        assert np.array_equal(in_memory.coefficients().cl(a, nu), loaded.coefficients().cl(a, nu))
        assert np.array_equal(in_memory.coefficients().cd(a, nu), loaded.coefficients().cd(a, nu))
    assert in_memory.coefficients().alpha_range == loaded.coefficients().alpha_range
    # the points held in memory are the CSV's numbers exactly (17 digits), and the file is what it was
    from glidecore.aero.fitting import read_raw

    raw = read_raw(loaded.recipe, loaded.base_dir)
    mem = O.curves_points(m, spec.curves["sample_step_deg"])
    for x, y in ((raw.lift_alpha_deg, mem.lift_alpha_deg), (raw.lift, mem.lift), (raw.drag, mem.drag)):
        assert np.array_equal(x, y)
    assert path.read_text() == O.species_toml(spec, m, base_sp, ["a test"])


def test_the_switch_scenario_object_is_what_its_written_file_reads_as():
    """The switch scenario is built as a Scenario object (issue 35); the file written for the user
    (scenario_text) reads back as exactly that object, for every host choice; the ramp is an object too."""
    from glidecore.design.switch import ramp_scenario, scenario_text, switch_scenario
    from glidecore.scenarios.spec import Scenario, parse_scenario

    spec = example("squirrel_switch")
    a = {"name": "node", "pitch_deg": 0.0, "gamma_deg": 19.99999999999999, "vx": 0.8985045084437708,
         "vz": -0.3270288964275181}
    b = {"name": "steep", "pitch_deg": 4.0, "gamma_deg": 35.00000000000001, "vx": 0.7, "vz": -0.49}
    for hosts in (None, ("libcosim",), ("fmpy", "libcosim")):
        sc = switch_scenario(spec, "/x/squirrel switch.toml", a, b, hosts)
        assert isinstance(sc, Scenario)
        assert parse_scenario(scenario_text(spec, "/x/squirrel switch.toml", a, b, hosts),
                              f"switch_{spec.name}.toml") == sc
    hold = spec.scenario["hold"]
    assert sc.pitch.times == (0.0, hold, 2 * hold) and sc.pitch.deg == (0.0, 4.0, 0.0)
    assert sc.stop_time == 3 * hold and sc.expect == {"kind": "step", "tolerance": 1e-6}
    ramp, times = ramp_scenario(spec, "s.toml", a, b)
    tr = 4.0 / spec.scenario["ramp_rate_deg"]
    assert ramp.pitch.interpolation == "linear" and ramp.pitch.times == tuple(times)
    assert times == [0.0, hold, hold + tr, 2 * hold + tr, 2 * hold + 2 * tr, 3 * hold + 2 * tr]
    assert ramp.pitch.deg == (0.0, 0.0, 4.0, 4.0, 0.0, 0.0) and ramp.hosts == ("fmpy",)
    with pytest.raises(GlideError, match="unknown host"):
        switch_scenario(spec, "s.toml", a, b, ("simulink",))


# --- verdicts that match the evidence (issue 31) ------------------------------------------------------------------
def _design(body, base='species = "squirrel"', starts=2):
    return parse_design(f'name = "v"\n[base]\n{base}\n{body}[solve]\nstarts = {starts}\n', "v.toml")


LIZARD = ('[limits]\ncl_change_relative = {r}\ncd_change_relative = {r}\n[[target]]\nname = "steep"\n'
          'kind = "equilibrium"\npitch_deg = 0.0\ngamma_deg = 28.0\ntype = "stable"\n')


def test_a_relative_limit_is_used_whole_not_a_fraction_of_it():
    """The chukar has no equilibrium at 28 deg at pitch 0 (its glide there is at 23.3 deg): CD/CL at alpha 28 deg
    must grow from 0.416 to tan 28 deg = 0.532, which CL - r and CD + r reach for r >= 0.1225. With r = 0.2
    (the issue's 'lizard') glide used to say 'cannot be met'; now it meets it, within the limits."""
    spec = parse_design(f'name = "v"\n[base]\nspecies = "chukar"\n{LIZARD.format(r=0.2)}[solve]\nstarts = 1\n', "v")
    b = get_species("chukar").coefficients()
    a = math.radians(28.0)
    ratio = float(b.cd(a) / b.cl(a))
    r_min = (math.tan(a) - ratio) / (math.tan(a) + ratio)  # (1 + r) / (1 - r) ratio = tan 28
    assert 0.12 < r_min < 0.125
    sol = solve(spec)
    assert sol.best is not None
    rows = verify(spec, sol.model(), b)
    assert all_met(rows), O.as_table(rows)
    ch = curve_change(b, sol.model())
    assert ch["cd_max_relative"] <= 0.2 + 1e-6 and ch["cd_max_relative"] > r_min - 1e-3


def test_below_the_smallest_sufficient_change_it_is_proved_infeasible():
    spec = parse_design(f'name = "v"\n[base]\nspecies = "chukar"\n{LIZARD.format(r=0.12)}[solve]\nstarts = 1\n', "v")
    sol = solve(spec)
    inf = infeasibility(sol)
    assert sol.best is None and inf.verdict == "infeasible" and inf.certificate.kind == "linear"
    groups = {r["group"] for r in inf.certificate.rows}
    assert groups == {"steep", "limit cl_change_relative", "limit cd_change_relative"}
    # every conflicting row holds at alpha 28 deg, and the subset is irreducible: without any one row the LP
    # can be met (an independent check of the deletion filter)
    assert all(abs(r["alpha_deg"] - 28.0) < 1e-9 for r in inf.certificate.rows)
    from glidecore.design import certify as C

    P = sol.problem
    Ae, be, ie, Ai, bi, ii = C.linear_rows(P)
    sel = [tuple(x) for x in inf.certificate.lp["subset"]]
    assert C._t_of(P, sel, Ae, be, Ai, bi) > C.CERTIFICATE_TOL
    for drop in range(len(sel)):  # irreducible: without any one of its rows the rest can be met
        assert C._t_of(P, sel[:drop] + sel[drop + 1:], Ae, be, Ai, bi) <= C.CERTIFICATE_TOL


def test_contradicting_targets_get_the_certificate_naming_both():
    two = ('[limits]\ncl_change = 0.3\ncd_change_relative = 0.3\n[[target]]\nname = "a"\nkind = "equilibrium"\n'
           'pitch_deg = 0.0\ngamma_deg = 25.0\ntype = "stable node"\n[[target]]\nname = "b"\nkind = "equilibrium"\n'
           'pitch_deg = -5.0\ngamma_deg = 30.0\ntype = "stable"\n')  # both at alpha 25 deg: CD/CL = tan 25 and tan 30
    inf = infeasibility(solve(_design(two)))
    assert inf.verdict == "infeasible" and {"a", "b"} <= {r["group"] for r in inf.certificate.rows}
    node_saddle = two.replace("pitch_deg = -5.0\ngamma_deg = 30.0\ntype = \"stable\"",
                              "pitch_deg = 0.0\ngamma_deg = 25.0\ntype = \"saddle\"")
    inf = infeasibility(solve(_design(node_saddle)))  # the same equilibrium, a node and a saddle
    assert inf.certificate.kind == "targets" and [r["group"] for r in inf.certificate.rows] == ["a", "b"]
    alone = node_saddle.replace('type = "stable node"\n', 'type = "stable node"\nalone = true\n', 1).replace(
        'gamma_deg = 25.0\ntype = "saddle"', 'gamma_deg = 40.0\ntype = "stable"')
    inf = infeasibility(solve(_design(alone)))
    assert inf.certificate.kind == "targets" and [r["group"] for r in inf.certificate.rows] == ["a", "b"]


def test_a_limit_missed_between_grid_points_is_refined_away():
    """The margin objective drives CD to its limit; between the 0.5-deg rows the curve passed it by 0.6 %.
    Without refinement that start is rejected; the refinement adds the angles and solves again."""
    base, body = KINDS["margin"]
    spec = parse_design(f'name = "k"\n[base]\n{base}\n{body}[solve]\nstarts = 1\n', "margin.toml")
    raw = solve(spec, refine_rounds=0)
    assert raw.best is None and raw.rejected
    sol = solve(spec)
    assert sol.best is not None and 1 <= len(sol.refinement) <= 3
    assert sol.refinement[0]["alpha_deg"] and "limit cd_change_relative" in sol.refinement[0]["groups"]
    b = get_species("squirrel").coefficients()
    assert all_met(verify(spec, sol.model(), b))


def test_planted_designs_are_found_and_never_called_infeasible():
    """A quick subset of the planted benchmark (benchmarks/design_bench.py and the slow test run all 42): the
    planted change uses 50 to 95 % of the limits, and glide meets the targets read off the planted curves."""
    from glidecore.design.planted import SPECIES, problems
    from glidecore.design.run import run_design

    ps = problems(2, kinds=("equilibrium", "no_saddle"), species=SPECIES[:1])
    assert [p.kinds[-1] for p in ps] == ["equilibrium", "no_saddle"]
    for p in ps:
        assert 0.5 <= min(p.usage.values()) and max(p.usage.values()) <= 0.95
        res = run_design(parse_design(p.text, p.name), None, "serial", skip=("robustness", "fmu", "switch", "report"))
        assert res.status == "met", (p.name, res.message)


@pytest.mark.slow
def test_the_planted_benchmark():
    from benchmarks.design_bench import bench_design

    res = bench_design(progress=False)
    assert res["problems"] >= 40 and len(res["species"]) == 6
    assert set(res["per_kind"]) == {"equilibrium", "bistable", "no_saddle", "hopf", "sensitivity", "basin"}
    assert res["said_infeasible"] == 0
    assert res["success_rate"] >= 0.95, [r for r in res["rows"] if r["status"] != "met"]


def test_the_sugar_gliders_hysteresis_window_is_found_and_verified():
    """The issue's second case: two stable glides between folds at 2 and 4 deg for the sugar glider, whose
    curves have no fold pair. It used to end 'not met: the branch starting at the 2.00 deg fold is not stable
    throughout' (the check asked for stability to the end of the piece, beyond what the target asks)."""
    from glidecore.analysis.equilibria import equilibria

    spec = parse_design('name = "sg"\n[base]\nspecies = "sugar_glider"\n[[target]]\nname = "switch"\n'
                        'kind = "bistable"\npitch_deg = [2.0, 4.0]\n[solve]\nstarts = 1\n', "sg.toml")
    b = get_species("sugar_glider").coefficients()
    sol = solve(spec, accept=lambda m: (all_met(verify(spec, m, b)), []))
    assert sol.best is not None
    m = sol.model()
    # independently: two stable glides at pitches inside the window, one outside on either side
    for p, n in ((2.5, 2), (3.0, 2), (3.5, 2), (1.5, 1), (4.5, 1)):
        assert sum(e.type.startswith("stable") for e in equilibria(m, math.radians(p))) == n, p


@pytest.mark.slow
def test_not_found_is_no_claim_of_infeasibility(glide, tmp_path):
    f = tmp_path / "nf.toml"
    f.write_text('name = "nf"\n[base]\nspecies = "squirrel"\n[limits]\ncl_change = 0.01\ncd_change_relative = 0.01\n'
                 '[[target]]\nname = "fast"\nkind = "equilibrium"\npitch_deg = 0.0\ngamma_deg = 22.83\n'
                 'type = "stable node"\nmax_real = -5.0\n[solve]\nstarts = 1\nmax_iterations = 50\n')
    r = glide("design", f, "--serial", "--skip", "robustness")
    assert r.returncode == 1, r.stderr
    assert "was not solved: no design found in 1 start and a homotopy" in r.stderr
    assert "no proof that none exists" in r.stderr and "cannot be met" not in r.stderr
    assert "fast: Re(lambda) <= -5: not met, short by" in r.stderr
