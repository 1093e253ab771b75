"""The glide FMUs: built for every species, valid, and run in fmpy (FMI 2 CS, FMI 3 CS and ME) and libcosim
with the library's results; ground, data range, bad input, state and instances."""

import json
import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import glidecore as g
from glidecore.fmu import build_all, build_fmu
from glidecore.fmu.host import FmuInstance

SNAKE = g.get_species("snake")
SC = SNAKE.physical_defaults().scales()
PITCH = float(np.deg2rad(5.0))
LAUNCH = {"vx0": 4.0, "vz0": -1.0}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    return {(sid, v): build_fmu(sid, v, out) for sid in ("snake", "squirrel", "chukar") for v in (2, 3)}


def _signal(value, t_end=1e6):
    return np.array([(0.0, value), (t_end, value)], dtype=[("time", float), ("pitch", float)])


def _rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(np.abs(np.asarray(b)), 1.0))


@pytest.mark.slow
def test_every_species_builds_and_validates_clean(tmp_path, cli):
    paths = build_all(out_dir=tmp_path)
    assert len(paths) == 2 * len(g.species_ids())
    for p in paths:
        assert validate_fmu(str(p)) == [], p
    names = sorted(p.name for p in paths)
    assert "snake_fmi2.fmu" in names and "snake_fmi3.fmu" in names
    # the command line does the same, and takes a user's species file
    user = tmp_path / "my_glider.csv"
    user.write_text("alpha_deg,cl,cd\n" + "\n".join(f"{a},{0.02 * a + 0.1},{0.1 + 0.0004 * a * a}"
                                                     for a in range(-10, 41, 5)) + "\n")
    r = cli("fmu", "build", user, "--fmi", "3", "--out", tmp_path / "user", "--json")
    assert r.returncode == 0, r.stderr
    (path,) = json.loads(r.stdout)
    assert path.endswith("my_glider_fmi3.fmu") and validate_fmu(path) == []


def test_model_description_units_and_defaults(fmus):
    for v in (2, 3):
        with zipfile.ZipFile(fmus["snake", v]) as z:
            xml = z.read("modelDescription.xml").decode()
            spec = json.loads(next(z.read(n) for n in z.namelist() if n.endswith("glide_model.json")))
            names = z.namelist()
        assert 'name="deg"' in xml and 'displayUnit="deg"' in xml and 'unit="kg/m3"' in xml
        assert 'stopTime="21.4"' in xml  # 30 rescaled time units of the snake: 30 sqrt(c / (g eps)) s
        # the species' model travels inside the FMU: tables, range, sizes, provenance; no glidecore, no data
        assert spec["species"]["id"] == "snake" and spec["alpha_range_deg"] == pytest.approx([-10, 60])
        assert spec["files"] == ["coefficients/Holden2014/aero_data_mod360.mat"] and spec["recipe"]["degree"] == 2
        assert spec["physical"]["epsilon"] == SC.epsilon
        d = spec["defaults"]
        assert d["rho"] * d["chord"] * d["area"] / (2 * d["mass"]) == pytest.approx(SC.epsilon, rel=1e-14)
        assert not any("glidecore/" in n or n.endswith(".mat") for n in names)
    with zipfile.ZipFile(fmus["chukar", 2]) as z:
        spec = json.loads(next(z.read(n) for n in z.namelist() if n.endswith("glide_model.json")))
    assert spec["defaults"]["rescaled"] is True and spec["physical"] is None  # no sizes: rescaled by default


@pytest.mark.parametrize("fmi, kind", [(2, "CoSimulation"), (3, "CoSimulation"), (3, "ModelExchange")])
def test_fmpy_runs_agree_with_the_library(fmus, fmi, kind):
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, t_max=10.0, dt=0.1)
    extra = {"solver": "CVode", "relative_tolerance": 1e-10} if kind == "ModelExchange" else {}
    r = simulate_fmu(str(fmus["snake", fmi]), fmi_type=kind, stop_time=10.0, output_interval=0.1,
                     input=_signal(PITCH), start_values=LAUNCH, output=["x", "z", "vx", "vz", "gamma"], **extra)
    assert len(r) == ref.t.size and r["time"] == pytest.approx(ref.t, abs=1e-9)
    for k in ("x", "z", "vx", "vz", "gamma"):
        assert _rel(r[k], getattr(ref, k)) < 1e-6, k


@pytest.mark.parametrize("h", [0.001, 0.01, 0.1, 0.5])
def test_accuracy_does_not_depend_on_the_communication_step(fmus, h):
    """Adaptive integration inside each step: at any grid the outputs equal glidecore.simulate to 1e-6."""
    t_end = 2.0 if h == 0.001 else 10.0
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, t_max=t_end, dt=h)
    for v in (2, 3):
        with FmuInstance(fmus["snake", v], start_values=dict(LAUNCH, pitch=PITCH)) as f:
            rows = [f.values(("x", "z", "vx", "vz"))]
            while f.time < t_end - h / 2:
                assert f.step(h) == 0
                rows.append(f.values(("x", "z", "vx", "vz")))
        for k in ("x", "z", "vx", "vz"):
            assert _rel([r[k] for r in rows], getattr(ref, k)) < 1e-6, (v, k)


def test_rescaled_units(fmus):
    ref = g.simulate("chukar", (1.0, 0.0), 0.0, t_max=5.0, dt=0.5)
    r = simulate_fmu(str(fmus["chukar", 2]), stop_time=5.0, output_interval=0.5,
                     start_values={"vx0": 1.0, "vz0": 0.0}, output=["vx", "vz", "lift", "cl"])
    assert _rel(r["vx"], ref.vx) < 1e-6 and _rel(r["vz"], ref.vz) < 1e-6
    # lift in units of the weight: v^2 CL (rescaled)
    assert r["lift"][-1] == pytest.approx((r["vx"][-1] ** 2 + r["vz"][-1] ** 2) * r["cl"][-1], rel=1e-12)


NS = 1_000_000_000  # libcosim's time unit: ns


def _libcosim(fmu, step):
    """One instance of ``fmu`` in a libcosim execution with a last-value observer: (execution, index,
    value references by name, observer)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(step * NS))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="glider"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    last = CosimObserver.create_last_value()
    ex.add_observer(observer=last)
    return ex, idx, vr, last


def test_libcosim_runs_the_fmu_with_the_same_results(fmus):
    ex, idx, vr, last = _libcosim(fmus["snake", 2], 0.01)
    ex.real_initial_value(idx, vr["vx0"], 4.0)
    ex.real_initial_value(idx, vr["vz0"], -1.0)
    ex.real_initial_value(idx, vr["pitch"], PITCH)
    assert ex.simulate_until(target_time=10 * NS)
    got = last.last_real_values(idx, [vr["x"], vr["z"], vr["vx"], vr["vz"]])
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, t_max=10.0)
    assert _rel(got, [ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]]) < 1e-6


def _exact_touchdown():
    """Touchdown of the snake from 10 m by DOP853 at rtol 1e-13 (its event on a 7th-order interpolant)."""
    from scipy.integrate import solve_ivp

    system = g.GlideSystem(SNAKE.coefficients(), "physical", SC)
    ground = lambda t, y: y[1]  # noqa: E731
    ground.terminal, ground.direction = True, -1
    sol = solve_ivp(lambda t, y: system.rhs(t, y, PITCH, outside="extend"), (0, 60), [0.0, 10.0, 4.0, -1.0], method="DOP853",
                    rtol=1e-13, atol=1e-13, events=ground)
    return sol.t_events[0][0], sol.y_events[0][0]


def test_landing_stops_at_the_touchdown_point(fmus):
    t_true, y_true = _exact_touchdown()
    ref = g.simulate(SNAKE, (4.0, -1.0), PITCH, physical=True, height=10.0, t_max=60.0)
    assert ref.status == "ground"
    for v in (2, 3):
        for h in (0.01, 0.25, 1.0):
            with FmuInstance(fmus["snake", v], start_values=dict(LAUNCH, z0=10.0, pitch=PITCH)) as f:
                statuses = []
                while not f.get("landed"):
                    statuses.append(f.step(h))
                assert set(statuses) == {0}
                touchdown = f.values(("x", "z", "vx", "vz", "landing_time"))
                # inside the step, not at its end: as exact as the integration (rtol 1e-10) at any step size
                assert abs(touchdown["landing_time"] - t_true) < 2e-8 and _rel(touchdown["x"], y_true[0]) < 1e-8
                assert touchdown["z"] == 0.0 and _rel([touchdown["vx"], touchdown["vz"]], y_true[2:]) < 1e-8
                assert touchdown["landing_time"] == pytest.approx(ref.t[-1], rel=1e-7)  # simulate: within 2e-8 s
                # later steps hold the touchdown state and ask the master to stop
                st = f.step(h)
                assert f.terminated and st == (2 if v == 2 else 0)
                assert f.values(("x", "z", "vx", "vz", "landing_time")) == touchdown
    # fmpy's one call returns the run up to touchdown, for both versions
    for v in (2, 3):
        r = simulate_fmu(str(fmus["snake", v]), stop_time=60.0, output_interval=0.25, input=_signal(PITCH),
                         start_values=dict(LAUNCH, z0=10.0), output=["x", "z", "landed", "landing_time"])
        assert r["landed"][-1] and r["time"][-1] < 60.0
        assert abs(r["landing_time"][-1] - t_true) < 2e-8 and r["x"][-1] == pytest.approx(y_true[0], rel=1e-8)


def test_landing_in_model_exchange(fmus):
    t_true, y_true = _exact_touchdown()
    r = simulate_fmu(str(fmus["snake", 3]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                     stop_time=60.0, output_interval=0.25, input=_signal(PITCH), start_values=dict(LAUNCH, z0=10.0),
                     output=["x", "z", "landed", "landing_time"])
    # CVode finds the ground through the event indicator z
    assert r["time"][-1] == pytest.approx(t_true, rel=1e-6)
    assert r["x"][-1] == pytest.approx(y_true[0], rel=1e-6) and abs(r["z"][-1]) < 1e-6


def test_libcosim_survives_a_landing(fmus):
    ex, idx, vr, last = _libcosim(fmus["snake", 2], 0.05)
    for k, val in dict(LAUNCH, z0=10.0, pitch=PITCH).items():
        ex.real_initial_value(idx, vr[k], val)
    ex.simulate_until(target_time=60 * NS)  # stops (returns False) at the step after touchdown: no crash
    t_true, y_true = _exact_touchdown()
    x, t_land = last.last_real_values(idx, [vr["x"], vr["landing_time"]])
    assert last.last_boolean_values(idx, [vr["landed"]]) == [True]
    assert x == pytest.approx(y_true[0], rel=1e-8) and abs(t_land - t_true) < 2e-8
    del ex, last


def test_leaving_the_data_range_warns_once_and_strict_refuses(fmus):
    """The snake at 5 deg launched slowly stalls past the data's 60 deg (paper: the wedge of figure 1g)."""
    launch = {"vx0": 0.3 * SC.velocity, "vz0": 0.0, "pitch": PITCH}
    ref = g.simulate(SNAKE, (launch["vx0"], 0.0), PITCH, physical=True)
    assert ref.status == "alpha_range"
    for v in (2, 3):
        with FmuInstance(fmus["snake", v], start_values=launch) as f:
            inside = []
            for _ in range(40):
                assert f.step(0.05) == 0
                inside.append(f.get("in_range"))
            assert inside[0] and not inside[-1]
            warnings = [m for s, m in f.messages if s == "warning"]
            assert len(warnings) == 1 and "outside the data range [-10, 60] deg" in warnings[0]
            assert math.isfinite(f.get("cl")) and f.get("cl") == pytest.approx(float(SNAKE.coefficients().cl(
                np.deg2rad(60.0))), rel=1e-12)  # held at the end of the range
        with FmuInstance(fmus["snake", v], start_values=dict(launch, strict=True)) as f:
            results = []
            for _ in range(40):
                before = f.values(("x", "z", "vx", "vz"))
                st = f.step(0.05)
                results.append(st)
                if st:
                    break
            assert st == (2 if v == 2 else 3) and f.values(("x", "z", "vx", "vz")) == before
            assert any("edge of the data range" in m for _, m in f.messages)
            t_refused = f.time  # the step that would cross the edge began here
            assert t_refused < ref.t[-1] <= t_refused + 0.05


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), math.radians(91.0), -2.0])
def test_bad_pitch_is_an_error_and_leaves_the_state_alone(fmus, bad):
    for v in (2, 3):
        with FmuInstance(fmus["snake", v], start_values=dict(LAUNCH, pitch=PITCH)) as f, \
                FmuInstance(fmus["snake", v], start_values=dict(LAUNCH, pitch=PITCH), name="ref") as ref:
            for fmu in (f, ref):
                assert fmu.step(0.1) == 0
            before = f.values(("x", "z", "vx", "vz"))
            f.set("pitch", bad)
            assert f.step(0.1) == (2 if v == 2 else 3)  # discard (FMI 2: pythonfmu has no error status) / error
            assert f.values(("x", "z", "vx", "vz")) == before
            assert any(s == "error" and "input pitch" in m for s, m in f.messages)
            assert math.isnan(f.get("alpha")) and math.isnan(f.get("lift")) and not f.get("in_range")  # no freeze
            f.set("pitch", PITCH)
            assert f.step(0.1) == 0 and ref.step(0.1) == 0
            assert f.values(("x", "z", "vx", "vz")) == ref.values(("x", "z", "vx", "vz"))  # bit for bit


@pytest.mark.parametrize("name, value", [("mass", 0.0), ("area", -1.0), ("chord", 0.0), ("rho", -1.2),
                                         ("g", float("nan"))])
def test_impossible_parameters_are_refused_naming_the_variable(fmus, name, value):
    for v in (2, 3):
        # at initialization: logged, and every step refused
        with FmuInstance(fmus["snake", v], start_values={name: value}) as f:
            assert any(s == "error" and f"cannot initialize: parameter {name} = " in m for s, m in f.messages)
            assert f.step(0.1) == (2 if v == 2 else 3)
        # during a run (tunable): the step is refused with the reason, the state stays
        with FmuInstance(fmus["snake", v], start_values=LAUNCH) as f:
            assert f.step(0.1) == 0
            before = f.values(("x", "z", "vx", "vz"))
            f.set(name, value)
            assert f.step(0.1) == (2 if v == 2 else 3)
            assert any(f"parameter {name} = " in m for _, m in f.messages)
            assert f.values(("x", "z", "vx", "vz")) == before
            assert math.isnan(f.get("lift"))


def test_model_exchange_reports_bad_input_without_crashing(fmus):
    with FmuInstance(fmus["snake", 3], kind="me", start_values=dict(LAUNCH, pitch=PITCH)) as f:
        good = f.derivatives()
        assert all(math.isfinite(d) for d in good)
        f.set("pitch", float("nan"))
        assert all(math.isnan(d) for d in f.derivatives())
        f.derivatives()
        errors = [m for s, m in f.messages if s == "error"]
        assert len(errors) == 1 and "input pitch = nan" in errors[0]  # logged once, not at every call
        f.set("pitch", PITCH)
        assert f.derivatives() == good


def test_state_rollback_serialisation_reset_and_instances(fmus):
    for v in (2, 3):
        with FmuInstance(fmus["snake", v], start_values=dict(LAUNCH, pitch=PITCH)) as a, \
                FmuInstance(fmus["snake", v], start_values={"vx0": 6.0, "vz0": 0.0}, name="b") as b:
            for _ in range(10):
                a.step(0.1)
                b.step(0.1)
            assert a.get("x") != b.get("x")  # two instances, two states
            saved = a.get_state()
            blob = a.serialize(saved)
            t0 = a.time
            first = []
            for _ in range(5):
                a.step(0.1)
                first.append(a.values(("x", "z", "vx", "vz", "gamma")))
            a.set_state(saved)
            a.time = t0
            again = []
            for _ in range(5):
                a.step(0.1)
                again.append(a.values(("x", "z", "vx", "vz", "gamma")))
            assert again == first  # bit-identical after a rollback
            a.set_state(a.deserialize(blob))
            a.time = t0
            a.step(0.1)
            assert a.values(("x", "z", "vx", "vz", "gamma")) == first[0]
            # landed, the warned flag and the integrator's step are part of the state too
            state = json.loads(blob.decode()) if blob[:1] == b"{" else None
            if state is not None:
                assert {"landed", "warned", "h", "landing_time"} <= set(state["model"])
            a.reset(LAUNCH)
            assert a.get("x") == 0.0 and a.get("vx") == 4.0 and a.get("pitch") == 0.0


def test_two_species_in_one_process_run_their_own_code(fmus):
    assert {p.name for p in fmus.values()} >= {"snake_fmi2.fmu", "squirrel_fmi2.fmu"}
    runs = {}
    for sid in ("snake", "squirrel"):
        sc = g.get_species(sid).physical_defaults().scales()
        v0 = (1.2 * sc.velocity, -0.1 * sc.velocity)
        with FmuInstance(fmus[sid, 2], start_values={"vx0": v0[0], "vz0": v0[1]}, name=sid) as f:
            for _ in range(20):
                f.step(0.1)
            runs[sid] = f.values(("x", "z", "vx", "vz"))
        ref = g.simulate(sid, v0, 0.0, physical=True, t_max=2.0)
        assert _rel(list(runs[sid].values()), [ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]]) < 1e-6, sid
    # and both at once, interleaved
    with FmuInstance(fmus["snake", 3]) as s, FmuInstance(fmus["squirrel", 3], name="sq") as q:
        s.step(0.1)
        q.step(0.1)
        assert s.get("cl") != q.get("cl")


def test_missing_numpy_is_reported_through_the_logger(fmus, tmp_path):
    """A host Python without numpy: the FMU instantiates, says what is missing and refuses steps, no crash."""
    code = f"""
import sys
from fmpy import extract, read_model_description
import fmpy.fmi2
from glidecore.fmu.host import FmuInstance
path = {str(fmus["snake", 2])!r}
md, folder = read_model_description(path), extract(path)  # fmpy needs numpy for these
for name in [m for m in sys.modules if m == "numpy" or m.startswith("numpy.")]:
    sys.modules[name] = None  # from here on, "import numpy" fails: the FMU's own imports cannot find it
with FmuInstance(path, unzipdir=folder, model_description=md) as f:
    print("step:", f.step(0.1))
    print("logged:", f.messages)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "step: 2" in r.stdout, r.stdout  # fmi2Discard
    logged = r.stdout.split("logged:")[1]
    assert "Install numpy into that Python" in logged and "cannot load the glide model" in logged


def test_building_after_running_fmus_in_the_same_process(fmus, tmp_path):
    """An FMU that ran here put its own copy of pythonfmu(3) on sys.path; a later build still gets binaries."""
    import sys as _sys

    for v in (2, 3):
        with FmuInstance(fmus["snake", v]) as f:
            f.step(0.1)
        name = "pythonfmu" if v == 2 else "pythonfmu3"
        for k in [k for k in _sys.modules if k == name or k.startswith(name + ".")]:
            del _sys.modules[k]  # as if the FMU's embedded copy had been the first one imported
        with FmuInstance(fmus["snake", v]) as f:
            f.step(0.1)
        p = build_fmu("constant", v, tmp_path)
        with zipfile.ZipFile(p) as z:
            assert any(n.startswith("binaries/") and n.endswith(".so") for n in z.namelist())
        assert validate_fmu(str(p)) == []


def test_rebuilding_an_fmu_that_ran_in_this_process(tmp_path):
    """The same model id built again after an instance of it ran here: the builder must see the new script,
    not the slave module the running FMU left in sys.modules (bound to the FMU's own pythonfmu copy)."""
    for v in (2, 3):
        first = build_fmu("constant", v, tmp_path / f"a{v}")
        name = "pythonfmu" if v == 2 else "pythonfmu3"
        for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
            del sys.modules[key]  # as in a process that runs an FMU before it builds one: the FMU's copy loads
        with FmuInstance(first, start_values={"vx0": 1.0, "vz0": 0.0}) as f:
            assert f.step(0.1) == 0
        again = build_fmu("constant", v, tmp_path / f"b{v}")
        assert validate_fmu(str(again)) == [] and again.name == first.name
