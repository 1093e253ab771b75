"""Scenarios: the files, every library scenario on each of its hosts, the closed loop in both hosts, the FMI
cross-check files, and the command line."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from glidecore import DataFileError, species_ids
from glidecore.scenarios.run import run_scenario, run_scenarios
from glidecore.scenarios.spec import EXPECT_KINDS, library, load_scenario, parse_scenario

LIB = library()
RUNS = [(name, host) for name, sc in LIB.items() for host in sc.hosts]


@pytest.fixture(scope="session")
def fmu_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu_cache")


def test_a_run_as_csv_reads_back_to_twelve_digits():
    """Run.csv_text (the one CSV writer of scenario and design-switch runs, issue 35): a header of the
    columns, then a row a point, every number within 12 significant digits of the run's (booleans as 0 and 1)."""
    import csv
    import io

    from glidecore.scenarios.hosts import Run

    t = np.array([0.0, 0.05, 0.1])
    data = {"vx": np.array([0.8, 1 / 3, -2.0e-7]), "gamma": np.array([0.1234567890123456, np.pi, 1e12 / 7]),
            "in_range": np.array([True, False, True]), "extra": np.array([9.0, 9.0, 9.0])}
    run = Run("fmpy", t, data, "stop time")
    rows = list(csv.reader(io.StringIO(run.csv_text())))
    assert rows[0] == ["t", "vx", "gamma", "in_range"]  # the recorded outputs only, in OUTPUTS order
    got = np.array(rows[1:], float)
    want = np.column_stack([t, data["vx"], data["gamma"], data["in_range"].astype(float)])
    assert got.shape == want.shape and np.allclose(got, want, rtol=5e-12, atol=0.0)  # half a unit of the 12th digit
    assert run.csv_text().endswith("\n") and "\r" not in run.csv_text()


def test_library_covers_what_the_paper_shows():
    kinds = {sc.expect["kind"] for sc in LIB.values()}
    assert kinds == set(EXPECT_KINDS)
    # settling on a stable equilibrium, and the FMU's own linearisation, for every built-in species
    for sid in species_ids():
        assert f"settle_{sid}" in LIB and f"linearization_{sid}" in LIB, sid
    fmus = {sc.fmu for sc in LIB.values()}
    assert fmus == {"fmi2-cs", "fmi3-cs", "fmi3-me"}
    assert sum("libcosim" in sc.hosts for sc in LIB.values()) >= 10


@pytest.mark.slow
@pytest.mark.parametrize("name, host", RUNS, ids=[f"{n}-{h}" for n, h in RUNS])
def test_scenario(name, host, library_runs):
    """Each run of the library (run once per session, shared with test_native_fmu) passes and wrote its files."""
    r = library_runs[(name, host)]
    assert r.passed, json.dumps(r.as_dict(), indent=1, default=str)
    # every check flies the glider, and writes its runs, except the FMU's own linearisation (no glide)
    assert bool(r.csv and r.plot) == (LIB[name].expect["kind"] != "linearization"), (r.csv, r.plot)
    for f in r.csv + r.plot:
        assert (library_runs.folder / f).stat().st_size > 0


@pytest.mark.slow
def test_closed_loop_gives_the_same_result_in_libcosim_and_fmpy(fmu_cache, tmp_path):
    sc = LIB["closed_loop_squirrel"]
    runs = {}
    for host in ("libcosim", "fmpy"):
        r = run_scenario(sc, host, out_dir=tmp_path / host, fmu_folder=fmu_cache)
        assert r.passed
        closed = next(f for f in r.csv if f.endswith("_a.csv"))
        runs[host] = np.genfromtxt(tmp_path / host / closed, delimiter=",", names=True)
    a, b = runs["libcosim"], runs["fmpy"]
    assert a.size == b.size and np.array_equal(a["t"], b["t"])
    for k in ("gamma", "pitch", "vx", "vz"):
        assert np.max(np.abs(a[k] - b[k])) < 1e-12, k  # the same Jacobi loop: the same numbers


@pytest.mark.slow
def test_crosscheck_files_reproduce_with_fmpy_simulate(tmp_path):
    from glidecore.scenarios.crosscheck import compare, write_crosscheck

    folders = write_crosscheck("snake", tmp_path)
    assert {f.name for f in folders} == {"glide_settle_snake", "glide_step_snake", "glide_landing_snake"}
    for f in folders:
        m = f.name
        assert f.parts[-6:-1] == ("fmus", "2.0", "cs", "linux64", "glide") or f.parts[-7:-2] == (
            "fmus", "2.0", "cs", "linux64", "glide")
        opt = dict(line.split(", ") for line in (f / f"{m}_ref.opt").read_text().splitlines())
        assert set(opt) == {"StartTime", "StopTime", "StepSize", "RelTol"}
        header = (f / f"{m}_ref.csv").read_text().splitlines()[0]
        assert header.startswith('"time",') and len(header.split(",")) <= 11
        assert (f / f"{m}_in.csv").read_text().splitlines()[0] == '"time","pitch"'
        out = tmp_path / f"{m}_out.csv"
        # fmpy's command line (the `fmpy` script's code), ended around pythonfmu's exit-time bug
        fmpy_cli = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.argv[0] = 'fmpy'; "
                    "code = main(); from glidecore.fmu.process_exit import exit_process; exit_process(code)"]
        r = subprocess.run([*fmpy_cli, "simulate", f"{m}.fmu", "--input-file", f"{m}_in.csv", "--stop-time",
                            opt["StopTime"], "--output-interval", opt["StepSize"], "--output-file", str(out),
                            "--output-variables", "x", "z", "vx", "vz", "gamma", "v"],
                           cwd=f, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert compare(out, f / f"{m}_ref.csv", float(opt["RelTol"])) <= float(opt["RelTol"]), m


BAD = {
    "unknown top key": ('colour = "red"\n', r"unknown key\(s\) \['colour'\]"),
    "missing species": (None, r"missing key 'species'"),
    "bad fmu": ('fmu = "fmi4"\n', r"fmu must be one of"),
    "bad units": ('units = "imperial"\n', r"units must be one of"),
    "negative step": ("step = -1.0\n", r"step must be positive"),
    "string stop": ('stop_time = "long"\n', r"stop_time must be a finite number"),
    "libcosim fmi3": ('hosts = ["libcosim"]\nfmu = "fmi3-cs"\n', r"libcosim runs FMI 2 co-simulation only"),
    "pitch kind": ('[pitch]\nkind = "sine"\ndeg = 1.0\n', r"\[pitch\] kind must be one of"),
    "pitch times": ('[pitch]\nkind = "steps"\ntimes = [0.0, 5.0]\ndeg = [1.0]\n', r"differ in length"),
    "pitch order": ('[pitch]\nkind = "ramp"\ntimes = [5.0, 0.0]\ndeg = [1.0, 2.0]\n', r"strictly increasing"),
    "pitch range": ('[pitch]\nkind = "steps"\ntimes = [0.0, 1.0]\ndeg = [1.0, 95.0]\n', r"deg\[1\] 95 is not a pitch angle: give degrees in \[-90, 90\]"),
    "expect kind": ('[expect]\nkind = "vibes"\n', r"\[expect\] kind must be one of"),
    "expect key": ('[expect]\nkind = "settle"\nrate_tol = 0.1\n', r"unknown key\(s\) \['rate_tol'\]"),
    "initial missing": ('[initial]\nvx = 1.0\n', r"\[initial\] needs vz"),
    "initial kind": ('[initial]\nkind = "random"\n', r"\[initial\] kind must be one of"),
    "sizes rescaled": ('[parameters]\nmass = 0.1\n', r"apply to units = 'physical' only"),
    "strict type": ('[parameters]\nstrict = "yes"\n', r"strict must be true or false"),
}
GOOD = {"top": 'species = "snake"\nfmu = "fmi2-cs"\nunits = "rescaled"\nstop_time = 10.0\nstep = 0.1\n',
        "initial": "[initial]\nvx = 1.0\nvz = -0.3\n", "pitch": '[pitch]\nkind = "constant"\ndeg = 0.0\n',
        "expect": '[expect]\nkind = "settle"\n'}


def _compose(change):
    parts = dict(GOOD)
    if change is None:
        parts["top"] = parts["top"].replace('species = "snake"\n', "")
    else:
        section = change.split("\n", 1)[0].strip("[]") if change.startswith("[") else "top"
        if section == "top":
            keys = {line.split(" = ")[0] for line in change.splitlines() if " = " in line}
            kept = [line for line in parts["top"].splitlines() if line.split(" = ")[0] not in keys]
            parts["top"] = "\n".join(kept) + "\n" + change
        else:
            parts[section] = change
    order = ["top", "initial", "pitch", "expect"] + [k for k in parts if k not in ("top", "initial", "pitch",
                                                                                       "expect")]
    return "".join(parts[k] for k in order)


def test_good_scenario_parses(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(_compose("[parameters]\nstrict = true\n"))
    sc = load_scenario(p)
    assert sc.name == "mine" and sc.parameters == {"strict": True} and sc.pitch.rad_at(3.0) == 0.0


@pytest.mark.parametrize("case", BAD)
def test_bad_scenario_files_name_the_file_and_key(case, tmp_path):
    change, message = BAD[case]
    p = tmp_path / "bad.toml"
    p.write_text(_compose(change))
    with pytest.raises(DataFileError, match=message) as exc:
        load_scenario(p)
    assert str(p) in str(exc.value)


def test_pitch_inputs():
    sc = parse_scenario(_compose('[pitch]\nkind = "steps"\ntimes = [0.0, 2.0]\ndeg = [1.0, 3.0]\n'), "s.toml")
    assert [round(np.degrees(sc.pitch.rad_at(t)), 12) for t in (0.0, 1.999, 2.0, 9.0)] == [1.0, 1.0, 3.0, 3.0]
    sc = parse_scenario(_compose('[pitch]\nkind = "ramp"\ntimes = [0.0, 2.0]\ndeg = [1.0, 3.0]\n'), "r.toml")
    assert np.degrees(sc.pitch.rad_at(0.5)) == pytest.approx(1.5, rel=1e-14)
    from glidecore.scenarios.hosts import pitch_signal

    sc = parse_scenario(_compose('[pitch]\nkind = "steps"\ntimes = [0.0, 2.0]\ndeg = [1.0, 3.0]\n'), "s.toml")
    sig = pitch_signal(sc)
    assert sig["time"].tolist() == [0.0, 2.0, 2.0, 10.0]  # a step is a repeated time for fmpy
    assert np.degrees(sig["pitch"]).round(12).tolist() == [1.0, 1.0, 3.0, 3.0]


def test_cli_lists_and_runs_and_fails_loudly(cli, tmp_path, fmu_cache, monkeypatch):
    monkeypatch.setenv("GLIDE_CACHE", str(fmu_cache))
    r = cli("scenarios", "list", "--json")
    assert r.returncode == 0 and {s["name"] for s in json.loads(r.stdout)} == set(LIB)
    r = cli("scenarios", "run", "settle_snake", "--host", "fmpy", "--json", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    (item,) = json.loads(r.stdout)["scenarios"]
    assert set(item) >= {"name", "species", "host", "fmi", "passed", "expected", "measured", "tolerance", "csv",
                         "plot"}
    assert item["passed"] and (tmp_path / item["csv"][0]).is_file() and (tmp_path / item["plot"][0]).is_file()
    # a user's scenario that cannot pass: exit status 1, and the table says FAIL
    p = tmp_path / "too_strict.toml"
    p.write_text(_compose('[expect]\nkind = "settle"\ntolerance = 1e-300\n'))
    monkeypatch.chdir(tmp_path)  # the default --out is ./scenario_runs
    r = cli("scenarios", "run", p, "--host", "fmpy")
    assert r.returncode == 1 and "FAIL" in r.stdout
    assert (tmp_path / "scenario_runs" / "too_strict__fmpy.png").is_file()
    r = cli("scenarios", "run", "no_such_scenario")
    assert r.returncode == 2 and "unknown scenario" in r.stderr


def test_fmu_cache_reuses_and_rebuilds(tmp_path):
    from glidecore.fmu.build import cached_fmu

    a = cached_fmu("constant", 2, folder=tmp_path)
    mtime = a.stat().st_mtime_ns
    assert cached_fmu("constant", 2, folder=tmp_path) == a and a.stat().st_mtime_ns == mtime
    user = tmp_path / "g.csv"
    user.write_text("alpha_deg,cl,cd\n" + "\n".join(f"{x},{0.02 * x + 0.1},{0.1 + 0.0004 * x * x}"
                                                     for x in range(-10, 41, 5)) + "\n")
    b = cached_fmu(str(user), 2, folder=tmp_path)
    user.write_text(user.read_text().replace("0.1,", "0.11,", 1))  # new data: a new FMU
    c = cached_fmu(str(user), 2, folder=tmp_path)
    assert b != c and b.parent.name != c.parent.name


def test_controller_fmu_validates_and_refuses_nan(tmp_path):
    from fmpy.validation import validate_fmu

    from glidecore.fmu.controller import build_controller
    from glidecore.fmu.host import FmuInstance

    p = build_controller(None, tmp_path, kp=-2.0, ki=-5.0, gamma_ref=0.5)
    assert validate_fmu(str(p)) == []
    with FmuInstance(p) as c:
        c.set("gamma", 0.6)
        assert c.step(0.1) == 0
        assert c.get("pitch") == pytest.approx(-2.0 * 0.1 - 5.0 * 0.1 * 0.1, rel=1e-14)
        c.set("gamma", float("nan"))
        assert c.step(0.1) == 2 and any("refused" in m for _, m in c.messages)


def test_controller_fmu_does_not_wind_up_beyond_a_pitch_limit(tmp_path):
    """Conditional integration (issue 32): while the command is beyond a pitch limit and the error pushes it
    further, the integral holds; otherwise it integrates. Each pitch is the law computed here by hand."""
    from glidecore.fmu.controller import build_controller
    from glidecore.fmu.host import FmuInstance

    kp, ki, ref, lim, h = -2.0, -5.0, 0.5, math.pi / 4, 0.1
    p = build_controller(None, tmp_path, kp=kp, ki=ki, gamma_ref=ref)
    with FmuInstance(p) as c:
        assert c.get("pitch_max") == lim and c.get("pitch_min") == -lim and c.get("pitch_trim") == 0.0
        c.set("gamma", 0.0)  # e = -0.5: kp e + ki e h = 1.25 > 45 deg, and the integral would push it higher
        assert c.step(h) == 0 and c.get("pitch") == lim
        c.set("gamma", ref + 0.01)  # back in range: the integral is still 0, so the pitch is the P term alone
        assert c.step(h) == 0
        assert c.get("pitch") == pytest.approx(kp * 0.01 + ki * 0.01 * h, rel=1e-14)
        c.set("gamma", ref + 0.5)  # below the lower limit, the error pushing further down: held again
        assert c.step(h) == 0 and c.get("pitch") == -lim
        c.set("gamma", ref + 0.02)
        assert c.step(h) == 0
        assert c.get("pitch") == pytest.approx(kp * 0.02 + ki * (0.01 + 0.02) * h, rel=1e-14)
        c.set("gamma", ref - 0.7)  # beyond the upper limit again: held, and the output is clipped
        assert c.step(h) == 0 and c.get("pitch") == lim
        c.set("gamma", ref)
        assert c.step(h) == 0 and c.get("pitch") == pytest.approx(ki * 0.03 * h, rel=1e-14)
