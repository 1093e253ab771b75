"""glide as a Modelica library (issue 19, part 4): ``glide modelica`` packages compiled by two pure-Python
Modelica compilers, pymoca + CasADi (in this Python) and the ``modelica`` package (Python >= 3.12, in a
virtual environment of its own), checked against the native FMU in fmpy (model exchange, CVode, rtol 1e-10).

Without pymoca/casadi, or without a Python >= 3.12 that has (or can get) the modelica package, the tests
that need them skip with one line naming the package.
"""

import ctypes
import html
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from glidecore.modelica import package_name, write_modelica
from glidecore.modelica.generate import package_text

#: the FMU's outputs that the Modelica Glider has (in_range compared as 0/1)
OUTPUTS = ("x", "z", "vx", "vz", "v", "gamma", "alpha", "lift", "drag", "in_range")
RTOL_AGREE = 1e-8


# --- the compilers ----------------------------------------------------------------------------------------

def _need_pymoca():
    try:
        import casadi  # noqa: F401
        import pymoca  # noqa: F401
    except ImportError:
        pytest.skip("pymoca + casadi not installed (pip install 'pymoca==0.12.*' 'casadi==3.7.*')")


@pytest.fixture(scope="session")
def modelica_py(request, tmp_path_factory):
    """The Python of a virtual environment with the modelica package ($GLIDE_MODELICA_PYTHON, or made once
    in pytest's cache folder from a Python >= 3.12 on this machine)."""
    from glidecore.errors import OutputError
    from glidecore.modelica.compilers import modelica_python

    try:
        folder = Path(request.config.cache.mkdir("glide_modelica_venv"))
    except (AttributeError, ValueError):
        folder = tmp_path_factory.mktemp("glide_modelica_venv")
    try:
        return modelica_python(folder / "venv")
    except OutputError as exc:
        pytest.skip(f"modelica package not available: {exc}")


@pytest.fixture(scope="module")
def packages(tmp_path_factory):
    """The Modelica packages of the snake and the squirrel, written once by write_modelica."""
    out = tmp_path_factory.mktemp("modelica")
    return {s: write_modelica(s, out) for s in ("snake", "squirrel")}


def _agreement(got: dict, ref: dict, names, prefix="glider.") -> dict:
    """max |got - ref| / max |ref| over the run, per variable."""
    return {n: float(np.max(np.abs(np.asarray(got[prefix + n], float) - np.asarray(ref[n], float)))
                     / max(float(np.max(np.abs(np.asarray(ref[n], float)))), 1e-300)) for n in names}


# --- the references: the native FMU in fmpy -----------------------------------------------------------

def _fmu_glide(species, stop, interval):
    """The default launch of ``species`` at pitch 0: fmpy.simulate_fmu on the native FMU, model exchange,
    CVode, rtol 1e-10."""
    from fmpy import simulate_fmu

    from glidecore.fmu.native import cached_native_fmu

    res = simulate_fmu(str(cached_native_fmu(species, 2)), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-10, stop_time=stop, output_interval=interval,
                       start_values={"pitch": 0.0}, output=list(OUTPUTS))
    return {"time": res["time"], **{n: res[n].astype(float) for n in OUTPUTS}}


class _ModelExchange:
    """The native FMI 2 FMU instantiated for model exchange with fmpy's low-level API, in continuous-time mode."""

    def __init__(self, species, start_values=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        from glidecore.fmu.native import cached_native_fmu

        path = str(cached_native_fmu(species, 2))
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(path),
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName="glider")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in (start_values or {}).items():
            self.fmu.setReal([self.vr[k]], [float(v)])
        self.fmu.exitInitializationMode()
        while self.fmu.newDiscreteStates()[0]:
            pass
        self.fmu.enterContinuousTimeMode()
        self.x, self.dx = np.zeros(4), np.zeros(4)
        self.px = self.x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self.pdx = self.dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def real(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set_state(self, x, pitch):
        self.x[:] = x
        self.fmu.setContinuousStates(self.px, 4)
        self.fmu.setReal([self.vr["pitch"]], [float(pitch)])

    def derivatives(self):
        self.fmu.getDerivatives(self.pdx, 4)
        return self.dx.copy()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _fmu_closed_loop(species, loop, times):
    """The continuous PI loop of Examples.ClosedLoop around the native FMU: fmpy's CVode (BDF, rtol 1e-10) on
    the FMU's four states plus the controller's integral; the integral's nominal is 1e-6 (so its absolute
    tolerance is 1e-16), the FMU states' 1 (fmpy's default)."""
    from fmpy.sundials import CVodeSolver

    me = _ModelExchange(species, {"vx0": loop["vx0"], "vz0": loop["vz0"], "pitch": loop["pitch_trim"]})
    state = {"integral": 0.0}

    def command():
        e = me.real("gamma")[0] - loop["gamma_ref"]
        u = loop["pitch_trim"] + loop["kp"] * e + loop["ki"] * state["integral"]
        return min(max(u, loop["pitch_min"]), loop["pitch_max"]), e

    def get_x(px, n):
        me.fmu.getContinuousStates(me.px, 4)
        a = np.ctypeslib.as_array(px, (n,))
        a[:4], a[4] = me.x, state["integral"]

    def set_x(px, n):
        a = np.ctypeslib.as_array(px, (n,))
        me.x[:] = a[:4]
        state["integral"] = float(a[4])
        me.fmu.setContinuousStates(me.px, 4)

    def get_dx(pdx, n):
        u, e = command()
        me.fmu.setReal([me.vr["pitch"]], [u])
        a = np.ctypeslib.as_array(pdx, (n,))
        raw = loop["pitch_trim"] + loop["kp"] * e + loop["ki"] * state["integral"]
        held = raw > loop["pitch_max"] and loop["ki"] * e > 0 or raw < loop["pitch_min"] and loop["ki"] * e < 0
        a[:4], a[4] = me.derivatives(), 0.0 if held else e  # conditional integration beyond a pitch limit

    def nominals(px, n):
        a = np.ctypeslib.as_array(px, (n,))
        a[:4], a[4] = 1.0, 1e-6

    class _NoInput:
        def apply(self, t):
            pass

    solver = CVodeSolver(nx=5, nz=0, get_x=get_x, set_x=set_x, get_dx=get_dx, get_z=lambda pz, n: None,
                         get_nominals=nominals, set_time=me.fmu.setTime, input=_NoInput(), startTime=times[0],
                         relativeTolerance=1e-10, maxNumSteps=10 ** 6)
    rows = []

    def record():
        u, _ = command()
        me.fmu.setReal([me.vr["pitch"]], [u])
        rows.append(me.real(*OUTPUTS[:-1]) + [float(me.fmu.getBoolean([me.vr["in_range"]])[0]), u,
                                               state["integral"]])

    record()
    t = times[0]
    for t_next in times[1:]:
        _, _, t = solver.step(t, t_next)
        me.fmu.setTime(t)
        me.fmu.completedIntegratorStep()
        record()
    me.close()
    cols = np.array(rows).T
    return {"time": np.asarray(times), **{n: cols[i] for i, n in enumerate(OUTPUTS)}, "pitch": cols[-2],
            "integral": cols[-1]}


# --- the package as text ---------------------------------------------------------------------------------

def _strip_strings(text: str) -> tuple[str, list[str], list[str]]:
    """(the code with every string literal and comment removed, the string literals' bodies, the comments),
    by Modelica's lexical rules: a string runs to the next unescaped quote; // to the end of the line; /* */."""
    code, strings, comments = [], [], []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            j = i + 1
            while text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            strings.append(text[i + 1:j])
            code.append('""')
            i = j + 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            comments.append(text[i:j])
            i = j
        elif text.startswith("/*", i):
            j = text.index("*/", i) + 2
            comments.append(text[i:j])
            i = j
        else:
            code.append(c)
            i += 1
    return "".join(code), strings, comments


def _unescape(body: str) -> str:
    table = {'"': '"', "\\": "\\", "n": "\n", "r": "\r", "t": "\t", "a": "\a", "b": "\b", "f": "\f", "v": "\v",
             "?": "?", "'": "'"}
    out, i = [], 0
    while i < len(body):
        if body[i] == "\\":
            out.append(table[body[i + 1]])
            i += 2
        else:
            out.append(body[i])
            i += 1
    return "".join(out)


def test_package_text_structure_units_and_no_msl(packages):
    text = packages["snake"].read_text(encoding="utf-8")
    assert packages["snake"].parent.name == "Glide_snake" and packages["snake"].name == "package.mo"
    code, strings, _ = _strip_strings(text)
    for cls in ("package Glide_snake", "package Coefficients", "block Lift", "block Drag", "function CL",
                "function CD", "function dCL", "function dCD", "function d2CL", "function d2CD",
                "function glideAngle", "model Glider", "package Examples", "model Glide", "model ClosedLoop"):
        assert cls in code, cls
    assert "Modelica." not in code and "import" not in code  # no Modelica Standard Library
    assert " for " not in code and "atan" not in code and "noEvent" not in code  # within pymoca's limits
    # every Real declaration carries a unit
    decls = re.findall(r"^\s*(?:(?:parameter|constant|input|output)\s+)*Real\s+\w+(\([^;]*?\))?", code, re.M)
    assert len(decls) > 40
    for d in re.finditer(r"^\s*(?:(?:parameter|constant|input|output)\s+)*Real\s+(\w+)(\([^;]*?\))?", text, re.M):
        assert d.group(2) and "unit =" in d.group(2), d.group(0)
    glider = code[code.index("model Glider"):code.index("end Glider;")]
    for p in ("mass", "area", "chord", "rho", "g", "x0", "z0", "vx0", "vz0"):
        assert re.search(rf"parameter Real {p}\(", glider), p
    assert "parameter Boolean rescaled" in glider and "input Real pitch(" in glider
    for o in OUTPUTS:
        assert re.search(rf"output (Real|Boolean) {o}\b", glider), o
    # documentation: the source of the data and the paper's equations
    info = " ".join(_unescape(s) for s in strings)
    assert "Holden et al. 2014" in info and "Yeaton" in info and "der(vx) = -v (CL vz + CD vx)" in info


@pytest.mark.slow
def test_tables_are_the_native_fmus_exactly(packages, tmp_path):
    """The Lift and Drag blocks as CasADi evaluates them (pymoca) equal the tables the FMU evaluates, bit for
    bit, at 20000 angles inside and outside the data range and at every breakpoint."""
    _need_pymoca()
    from glidecore.runtime.tables import CoefficientTables
    from glidecore.fmu.spec import model_spec
    from glidecore.modelica.compilers import explicit_ode, pymoca_model

    for species in ("snake", "squirrel"):
        tables = CoefficientTables.from_dict(model_spec(species)["coefficients"])
        rng = np.random.default_rng(19)
        lo, hi = tables.alpha_range
        alphas = np.concatenate([rng.uniform(lo - 0.3, hi + 0.3, 20000), tables.lift.breaks, tables.drag.breaks,
                                 [lo, hi, np.nextafter(lo, -1), np.nextafter(hi, 2)]])
        for block, pw in (("Lift", 0), ("Drag", 1)):
            ode = explicit_ode(pymoca_model(packages[species].parent, f"{package_name(species)}.Coefficients.{block}"),
                               ["c"])
            got = np.array(ode.g.map(alphas.size)(0.0, np.zeros((0, alphas.size)), alphas[None, :])).ravel()
            want = np.array([tables.clcd_float(float(a))[pw] for a in alphas])
            assert np.array_equal(got, want), (species, block, np.max(np.abs(got - want)))


@pytest.mark.slow
def test_glider_equations_equal_the_native_fmus(tmp_path):
    """At random states and pitches (also outside the data range), the derivatives and outputs of the
    Glider as pymoca compiles it equal the native FMU's (model exchange): the same model, operation for
    operation, up to the rounding of the glide angle (Newton steps instead of atan2)."""
    _need_pymoca()
    from glidecore.fmu.spec import model_spec
    from glidecore.modelica.compilers import explicit_ode, pymoca_model

    names = ("v", "gamma", "alpha", "cl", "cd", "ax", "az", "lift", "drag", "in_range")
    worst = {}
    for species in ("snake", "squirrel", "constant", "chukar", "sugar_glider_fur"):
        spec = model_spec(species)
        name = package_name(species)
        (tmp_path / name).mkdir()
        (tmp_path / name / "package.mo").write_text(package_text(spec, None), encoding="utf-8")
        ode = explicit_ode(pymoca_model(tmp_path / name, f"{name}.Glider"), names)
        assert ode.states == ["x", "z", "vx", "vz"] and ode.inputs == ["pitch"]
        speed = math.hypot(spec["defaults"]["vx0"], spec["defaults"]["vz0"])
        rng = np.random.default_rng(7)
        me = _ModelExchange(species)
        try:
            for _ in range(300):
                x = [rng.uniform(-5, 5), rng.uniform(-5, 5), speed * rng.uniform(0.2, 1.5),
                     speed * rng.uniform(-1.5, 0.5)]
                pitch = math.radians(rng.uniform(-20, 20))
                me.set_state(x, pitch)
                d_fmu = me.derivatives()
                o_fmu = me.real(*names[:-1]) + [float(me.fmu.getBoolean([me.vr["in_range"]])[0])]
                d_mo = np.array(ode.f(0.0, x, pitch)).ravel()
                o_mo = np.array(ode.g(0.0, x, pitch)).ravel()
                scale = np.maximum(np.abs(d_fmu), np.abs(d_fmu).max())
                worst[species] = max(worst.get(species, 0.0), float(np.max(np.abs(d_mo - d_fmu) / scale)),
                                     float(np.max(np.abs(o_mo - o_fmu) / np.maximum(np.abs(o_fmu), 1.0))))
                assert o_mo[-1] == o_fmu[-1]  # in_range
        finally:
            me.close()
    assert max(worst.values()) <= 1e-13, worst


# --- simulations against the native FMU ------------------------------------------------------------------

def test_snake_glide_pymoca_agrees_with_the_native_fmu(packages):
    _need_pymoca()
    from glidecore.modelica.compilers import simulate_pymoca

    ref = _fmu_glide("snake", 10.0, 0.1)
    assert np.ptp(ref["gamma"]) > 0.4 and ref["x"][-1] > 50  # a real glide: it turns and goes far
    got = simulate_pymoca(packages["snake"].parent, "Glide_snake.Examples.Glide", ref["time"],
                          [f"glider.{n}" for n in OUTPUTS])
    err = _agreement(got, ref, OUTPUTS)
    assert max(err.values()) <= RTOL_AGREE, err


@pytest.mark.slow
def test_snake_glide_modelica_package_agrees_with_the_native_fmu(packages, modelica_py):
    from glidecore.modelica.compilers import simulate_modelica

    ref = _fmu_glide("snake", 10.0, 0.1)
    got = simulate_modelica(modelica_py, [packages["snake"]], "Glide_snake.Examples.Glide", ref["time"],
                            [f"glider.{n}" for n in OUTPUTS])
    err = _agreement(got, ref, OUTPUTS)
    assert got["events"] > 0  # the breakpoints crossed are events there
    assert max(err.values()) <= RTOL_AGREE, err


@pytest.fixture(scope="module")
def closed_loop(packages):
    """The squirrel's closed-loop example: its design and the FMU reference."""
    from glidecore.modelica.design import closed_loop_design
    from glidecore.species import get_species

    loop = closed_loop_design(get_species("squirrel"))
    times = np.linspace(0.0, 10.0, 201)
    ref = _fmu_closed_loop("squirrel", loop, times)
    # the loop holds the saddle (33.15 deg); the same launch at fixed pitch leaves it
    assert loop["type"] == "saddle" and abs(math.degrees(loop["gamma_ref"]) - 33.148) < 1e-3
    assert abs(ref["gamma"][-1] - loop["gamma_ref"]) < 1e-9
    open_loop = _fmu_glide_from("squirrel", loop, times)
    assert abs(open_loop[-1] - loop["gamma_ref"]) > 0.1
    text = packages["squirrel"].read_text(encoding="utf-8")
    for key in ("kp", "ki", "gamma_ref", "pitch_trim"):
        assert re.search(rf"parameter Real {key}\(.*?\) = {re.escape(repr(loop[key]))} ", text), key
    return loop, ref


def _fmu_glide_from(species, loop, times):
    from fmpy import simulate_fmu

    from glidecore.fmu.native import cached_native_fmu

    res = simulate_fmu(str(cached_native_fmu(species, 2)), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-10, stop_time=float(times[-1]), output_interval=0.05,
                       start_values={"pitch": loop["pitch_trim"], "vx0": loop["vx0"], "vz0": loop["vz0"]},
                       output=["gamma"])
    return res["gamma"]


def _check_loop(got, ref):
    err = _agreement(got, ref, OUTPUTS)
    assert max(err.values()) <= RTOL_AGREE, err
    # the controller's output, on the scale of the angle of attack it is part of
    assert np.max(np.abs(got["glider.pitch"] - ref["pitch"])) <= RTOL_AGREE * np.max(np.abs(ref["alpha"]))


def test_closed_loop_pymoca_agrees_with_the_native_fmu(packages, closed_loop):
    _need_pymoca()
    from glidecore.modelica.compilers import simulate_pymoca

    _, ref = closed_loop
    got = simulate_pymoca(packages["squirrel"].parent, "Glide_squirrel.Examples.ClosedLoop", ref["time"],
                          [f"glider.{n}" for n in OUTPUTS] + ["glider.pitch", "integral"])
    _check_loop(got, ref)


@pytest.mark.slow
def test_closed_loop_modelica_package_agrees_with_the_native_fmu(packages, closed_loop, modelica_py):
    from glidecore.modelica.compilers import simulate_modelica

    _, ref = closed_loop
    got = simulate_modelica(modelica_py, [packages["squirrel"]], "Glide_squirrel.Examples.ClosedLoop",
                            ref["time"], [f"glider.{n}" for n in OUTPUTS] + ["glider.pitch", "integral"])
    _check_loop(got, ref)


@pytest.mark.slow
def test_functions_are_exact_in_the_modelica_package(packages, modelica_py, tmp_path):
    """The functions CL, CD, dCL, dCD, d2CL, d2CD and glideAngle, evaluated by the modelica package along
    time = the argument, equal glide's tables (and atan2) at 400 points."""
    from glidecore.runtime.tables import CoefficientTables
    from glidecore.fmu.spec import model_spec
    from glidecore.modelica.compilers import simulate_modelica

    tables = CoefficientTables.from_dict(model_spec("snake")["coefficients"])
    lo, hi = tables.alpha_range
    probe = tmp_path / "Probe.mo"
    calls = ["Coefficients.CL(a)", "Coefficients.CD(a)", "Coefficients.dCL(a)", "Coefficients.dCD(a)",
             "Coefficients.d2CL(a)", "Coefficients.d2CD(a)", "glideAngle(cos(a), -sin(a))"]
    # function calls in the equation section (the modelica package 0.0.205 does not translate one in a binding)
    probe.write_text("model Probe \"the package's functions at alpha = time + alpha_min - 0.1\"\n"
                     '  Real s(start = 0, fixed = true, unit = "s");\n  Real a(unit = "rad");\n'
                     + "".join(f'  Real v{k + 1}(unit = "1");\n' for k in range(len(calls)))
                     + f"equation\n  der(s) = 1;\n  a = time + ({lo!r} - 0.1);\n"
                     + "".join(f"  v{k + 1} = Glide_snake.{c};\n" for k, c in enumerate(calls))
                     + "end Probe;\n", encoding="utf-8")
    times = np.linspace(0.0, hi - lo + 0.2, 400)
    got = simulate_modelica(modelica_py, [packages["snake"], probe], "Probe", times,
                            ["a"] + [f"v{k}" for k in range(1, 8)])
    a = got["a"]
    inside = (a >= lo) & (a <= hi)
    held = np.array([tables.clcd_float(float(x)) for x in a]).T
    want = [held[0], held[1], tables.lift(a, 1), tables.drag(a, 1), tables.lift(a, 2), tables.drag(a, 2), a]
    for k, w in enumerate(want):
        g = got[f"v{k + 1}"]
        if k in (2, 3, 4, 5):  # derivatives: the tables' polynomials, end pieces continued (as glide_coefficient)
            assert np.allclose(g, w, rtol=1e-14, atol=1e-14), k
        elif k == 6:
            assert np.max(np.abs(g - w)) <= 1e-15, k
        else:
            assert np.array_equal(g, w), (k, np.max(np.abs(g - w)))
    assert inside.any() and (~inside).any()


# --- user text, the CLI ----------------------------------------------------------------------------------

HOSTILE = ('Evil "quoted" \\back\\slash\\ */ /* // %s %n ?? line\nbreak\r\n\ttab \u00e4\u4e2d\u6587\U0001f600 '
           '<b>bold</b> & "; end Glider; model Injected "x" end Injected; \x01')


@pytest.fixture(scope="module")
def hostile_package(tmp_path_factory):
    """The package of a species file whose name, source and note are :data:`HOSTILE` (id evil-glider)."""
    folder = tmp_path_factory.mktemp("hostile")
    table = "alpha_deg,cl,cd\n" + "".join(f"{a},{0.02 * a + 0.1:.4f},{0.3 + 0.0004 * a * a:.4f}\n"
                                          for a in range(-10, 41, 5))
    (folder / "coeffs.csv").write_text(table)
    (folder / "evil.toml").write_text(
        'id = "evil-glider"\n' + "".join(f"{k} = {json.dumps(HOSTILE, ensure_ascii=False)}\n"
                                         for k in ("name", "source", "note"))
        + '[data]\ntable = "coeffs.csv"\n', encoding="utf-8")
    path = write_modelica(folder / "evil.toml", folder / "out")
    assert path == (folder / "out" / "Glide_evil_glider" / "package.mo").resolve()
    assert sorted(p.name for p in (folder / "out").rglob("*")) == ["Glide_evil_glider", "package.mo"]
    return path


def test_hostile_species_text_only_inside_escaped_strings(hostile_package):
    """A species file whose name, source and note hold quotes, backslashes, comment markers, newlines, %,
    markup, Modelica code and non-ASCII letters: every such text is inside a string literal and reads back
    exactly, and the package still compiles and runs in pymoca."""
    from glidecore.io.escape import xml_text

    text = hostile_package.read_text(encoding="utf-8")
    code, strings, comments = _strip_strings(text)
    for marker in ("Evil", "Injected", "back", "%s", "\u00e4", "\U0001f600", "bold", "\r", "\t"):
        assert marker not in code, marker
        assert not any(marker in c for c in comments), marker
    assert code.count("end Glider;") == 1 and "model Injected" not in code
    assert all("\n" not in s and "\r" not in s for s in strings)
    shown = xml_text(HOSTILE).replace("\x01", "")
    texts = [_unescape(s) for s in strings]
    assert any(shown in t for t in texts)  # a description: the text itself
    assert any(html.escape(shown, quote=True) in t for t in texts)  # documentation: as HTML text
    _need_pymoca()
    from glidecore.modelica.compilers import simulate_pymoca

    r = simulate_pymoca(hostile_package.parent, "Glide_evil_glider.Examples.Glide", [0.0, 1.0], ["glider.gamma"])
    assert np.isfinite(r["glider.gamma"]).all() and r["glider.gamma"][-1] != r["glider.gamma"][0]


@pytest.mark.slow
def test_hostile_species_compiles_in_the_modelica_package(hostile_package, modelica_py):
    from glidecore.modelica.compilers import simulate_modelica

    r = simulate_modelica(modelica_py, [hostile_package], "Glide_evil_glider.Examples.Glide", [0.0, 1.0],
                          ["glider.gamma"])
    assert np.isfinite(r["glider.gamma"]).all() and r["glider.gamma"][-1] != r["glider.gamma"][0]


def test_cli_writes_the_package(tmp_path, capsys):
    import argparse

    from glidecore.cli import modelica as cli_modelica

    p = argparse.ArgumentParser(prog="glide")
    cli_modelica.add_parsers(p.add_subparsers(dest="command"))
    args = p.parse_args(["modelica", "snake", "--out", str(tmp_path), "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["package"] == "Glide_snake" and Path(out["file"]).is_file()
    assert out["models"] == ["Glide_snake.Glider", "Glide_snake.Examples.Glide", "Glide_snake.Examples.ClosedLoop"]
    args = p.parse_args(["modelica", "no_such_species", "--out", str(tmp_path)])
    from glidecore.errors import GlideError

    with pytest.raises(GlideError, match="unknown species"):
        args.func(args)
