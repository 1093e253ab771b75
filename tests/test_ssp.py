"""SSP 1.0 packages (issue 19, part 3): `glide ssp build` writes a system that libcosim runs with
CosimExecution.from_ssp_file, equal to glidecore.simulate (glider alone) and to the OSP closed-loop run of the
closed-loop scenario; the files validate against the SSP 1.0 schemas; `glide ssp check` and read_ssp refuse
malformed or hand-edited packages naming the element.

libcosim runs in child processes: the Python FMUs' binaries carry pythonfmu's exit-time bug
(glidecore/fmu/process_exit.py), and a malformed package could take libcosim down; the child's stderr (libcosim
logging at warning level, on stdout) is checked too, since libcosim skips a parameter it cannot apply with only a
warning.
"""

import argparse
import importlib
import importlib.util
import io
import json
import math
import re
import shutil
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

import glidecore as g
from glidecore.errors import DataFileError, ParameterError
from glidecore.ssp import FMI3_REFUSED, NS, build_ssp, read_ssp

pytest.importorskip("libcosimpy", reason="libcosimpy is not installed (pip install libcosimpy)")

#: run in a child: an .ssp with from_ssp_file, or the OSP closed-loop pair of glidecore.scenarios.closed_loop
CHILD = r"""
import json, sys
job = json.loads(sys.argv[1])
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.WARNING)
out = {}
if job["kind"] == "ssp":
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    if job.get("step"):
        ex = CosimExecution.from_ssp_file(ssp_path=job["ssp"], step_size=int(round(job["step"] * 1e9)))
    else:
        ex = CosimExecution.from_ssp_file(ssp_path=job["ssp"])
    idx = {i.name.decode(): i.index for i in ex.slave_infos()}
    vr = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in idx.items()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    names = job["names"]
    rows = []
    for k in range(job["steps"]):
        if not ex.step(1):
            break
        rows.append(obs.last_real_values(idx["glider"], [vr["glider"][n] for n in names]))
    out = {n: [r[i] for r in rows] for i, n in enumerate(names)}
    out["components"] = sorted(idx)
    out["time_ns"] = ex.status().current_time
else:
    from pathlib import Path
    from glidecore.scenarios.closed_loop import run_libcosim_pair
    d = run_libcosim_pair(Path(job["folder"]), Path(job["glider"]), Path(job["controller"]), job["gv"],
                          job["cv"], job["stop"], job["step"])
    out = {k: v.tolist() for k, v in d.items()}
print(json.dumps(out))
from glidecore.fmu.process_exit import exit_process
exit_process(0)
"""


def libcosim(job: dict, timeout: float = 300) -> dict:
    r = subprocess.run([sys.executable, "-c", CHILD, json.dumps(job)], capture_output=True, text=True,
                       timeout=timeout)
    assert r.returncode == 0, r.stderr[-3000:]
    log = r.stdout + r.stderr  # libcosim logs on stdout
    assert "[warning]" not in log and "[error]" not in log, log[-3000:]  # every value applied, nothing refused
    return json.loads(r.stdout.strip().splitlines()[-1])


def run_ssp(path, steps: int, names=("x", "z", "vx", "vz", "gamma", "pitch"), step=None) -> dict:
    return libcosim({"kind": "ssp", "ssp": str(path), "steps": steps, "names": list(names), "step": step})


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1.0))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("ssp")


@pytest.fixture(scope="module")
def snake_ssp(folder):
    return build_ssp("snake", folder / "snake.ssp")


@pytest.fixture(scope="module")
def loop_ssp(folder):
    """The closed-loop scenario's system as an .ssp: its launch, trim pitch, step and stop time."""
    from glidecore.scenarios.spec import library

    sc = library()["closed_loop_squirrel"]
    return sc, build_ssp(sc.species, folder / "loop.ssp", controller=True, pitch=sc.pitch.final_rad(),
                         launch=(sc.initial["vx"], sc.initial["vz"]), equilibrium=sc.expect["equilibrium"],
                         step=sc.step, stop_time=sc.stop_time)


# ---------------------------------------------------------------------------------------------------------------
# (a) the glider alone in libcosim equals glidecore.simulate


def test_glider_alone_in_libcosim_equals_simulate(snake_ssp):
    from glidecore.fmu.spec import model_spec

    d = model_spec("snake")["defaults"]  # the default launch, independently of the package
    info = read_ssp(snake_ssp)
    assert info.step == 0.01 and [c.name for c in info.components] == ["glider"] and not info.connections
    t_end = 3.0
    r = run_ssp(snake_ssp, int(round(t_end / info.step)))  # the step from the package's OSP annotation
    ref = g.simulate("snake", (d["vx0"], d["vz0"]), 0.0, physical=True, t_max=t_end)
    assert len(r["x"]) == 300
    for k in ("x", "z", "vx", "vz", "gamma"):
        assert rel(r[k][-1], getattr(ref, k)[-1]) < 1e-6, k
    assert max(abs(p) for p in r["pitch"]) == 0.0


def test_the_parameter_sets_values_are_the_ones_libcosim_applies(folder):
    # a launch, a height and a pitch other than the FMU's defaults: the run follows them, so the .ssv is read
    pitch = math.radians(2.0)
    path = build_ssp("snake", folder / "launch.ssp", pitch=pitch, launch=(4.0, -1.0), height=50.0, step=0.02)
    p = read_ssp(path).component("glider").parameters
    assert (p["vx0"], p["vz0"], p["z0"], p["pitch"]) == (4.0, -1.0, 50.0, pitch)
    r = run_ssp(path, 100, names=("x", "z", "vx", "vz", "pitch", "vx0", "z0"))
    ref = g.simulate("snake", (4.0, -1.0), pitch, physical=True, height=50.0, t_max=2.0)
    assert r["vx0"][-1] == 4.0 and r["z0"][-1] == 50.0 and r["pitch"][-1] == pitch
    for k in ("x", "z", "vx", "vz"):
        assert rel(r[k][-1], getattr(ref, k)[-1]) < 1e-6, k


@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                    reason="no C compiler for the native FMU (apt-get install gcc)")
@pytest.mark.slow
def test_the_native_glider_in_an_ssp(folder, snake_ssp):
    path = build_ssp("snake", folder, native=True)
    assert path == folder / "snake_native.ssp"
    info = read_ssp(path)
    assert info.component("glider").source == "resources/snake_native_fmi2.fmu"
    assert info.component("glider").model_identifier == "glide_snake_native"
    a, b = run_ssp(path, 200), run_ssp(snake_ssp, 200)
    for k in ("x", "z", "vx", "vz"):  # the native FMU's states are the Python FMU's
        assert rel(a[k], b[k]) < 1e-12, k


# ---------------------------------------------------------------------------------------------------------------
# (b) the closed loop equals today's OSP closed-loop run


def _osp_run(sc, tmp_path) -> dict:
    """The closed-loop scenario's libcosim run, set up exactly as glidecore.scenarios.checks.check_closed_loop."""
    from glidecore.fmu.build import build_fmu
    from glidecore.fmu.controller import build_controller, design_pi
    from glidecore.scenarios.hosts import start_values

    pitch = sc.pitch.final_rad()
    design = design_pi(sc.species, pitch, sc.expect["equilibrium"], sc.units, sc.step)
    glider = build_fmu(sc.species, 2, tmp_path / "fmus")
    ctl = build_controller(design, tmp_path / "ctl", stop_time=sc.stop_time)
    gv = {k: v for k, v in start_values(sc, sc.initial).items() if k != "pitch"}
    cv = {"kp": design.kp, "ki": design.ki, "gamma_ref": design.gamma_ref, "pitch_trim": design.pitch_trim}
    run = libcosim({"kind": "osp", "folder": str(tmp_path / "system"), "glider": str(glider),
                    "controller": str(ctl), "gv": gv, "cv": cv, "stop": sc.stop_time, "step": sc.step})
    return run, design


@pytest.mark.slow
def test_closed_loop_ssp_equals_the_osp_closed_loop_run(loop_ssp, tmp_path):
    sc, path = loop_ssp
    info = read_ssp(path)
    assert [c.name for c in info.components] == ["glider", "controller"]
    assert info.connections == ((("glider", "gamma"), ("controller", "gamma")),
                                (("controller", "pitch"), ("glider", "pitch")))
    osp, design = _osp_run(sc, tmp_path)
    assert info.component("controller").parameters["kp"] == design.kp  # the scenario's design
    assert info.component("controller").parameters["ki"] == design.ki
    n = int(round(sc.stop_time / sc.step))
    r = run_ssp(path, n)
    assert len(r["gamma"]) == len(osp["gamma"]) == n
    assert np.max(np.abs(np.subtract(r["gamma"], osp["gamma"]))) <= 1e-9
    for k in ("pitch", "vx", "vz"):
        assert np.max(np.abs(np.subtract(r[k], osp[k]))) <= 1e-9, k
    # and it is the closed loop: the saddle (unstable at fixed pitch) is held
    assert abs(r["gamma"][-1] - design.gamma_ref) < 1e-4 and max(np.abs(r["pitch"])) > 0


@pytest.mark.slow
def test_the_gains_come_from_the_controllers_parameter_set(loop_ssp, tmp_path):
    # a hand-edited gain changes the run: libcosim applies controller.ssv, not the FMU's built-in defaults
    sc, path = loop_ssp
    edited = tmp_path / "edited.ssp"
    kp = read_ssp(path).component("controller").parameters["kp"]
    _rewrite(path, edited, "resources/controller.ssv",
             lambda t: t.replace(f'value="{kp!r}"', f'value="{kp / 2!r}"'))
    assert read_ssp(edited).component("controller").parameters["kp"] == kp / 2
    a, b = run_ssp(path, 100), run_ssp(edited, 100)
    assert np.max(np.abs(np.subtract(a["pitch"], b["pitch"]))) > 1e-6


# ---------------------------------------------------------------------------------------------------------------
# the files are SSP 1.0: the standard's schemas (shipped with fmpy) and a second reader (fmpy.ssp)


def test_the_package_validates_against_the_ssp_1_0_schemas(loop_ssp, snake_ssp, tmp_path):
    from fmpy.ssp.ssd import read_ssd

    sc, path = loop_ssp
    ssd = read_ssd(str(path), validate=True)  # SystemStructure.ssd and every referenced .ssv, against the XSDs
    assert ssd.version == "1.0" and {u.name for u in ssd.units} >= {"rad", "m", "m/s"}
    comps = {c.name: c for c in ssd.system.elements}
    assert comps["glider"].source == "resources/squirrel_fmi2.fmu"
    values = {p.name: p for p in comps["controller"].parameterBindings[0].parameterValues[0].parameters}
    assert float(values["kp"].value) == read_ssp(path).component("controller").parameters["kp"]
    assert values["gamma_ref"].unit == "rad"
    assert [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections] == [
        ("glider", "gamma", "controller", "gamma"), ("controller", "pitch", "glider", "pitch")]
    read_ssd(str(snake_ssp), validate=True)
    # the validation does run: an element the schema does not allow fails it
    bad = tmp_path / "bad.ssp"
    _rewrite(path, bad, "SystemStructure.ssd", lambda t: t.replace("<ssd:Elements>", "<ssd:Elements><ssd:Bogus/>"))
    with pytest.raises(Exception, match="Failed to validate"):
        read_ssd(str(bad), validate=True)


def _fmu_start(ssp, member: str, name: str) -> str:
    """The start value of ``name`` in the model description of the FMU ``member`` of the package."""
    from xml.etree import ElementTree as ET

    with zipfile.ZipFile(ssp) as z, zipfile.ZipFile(io.BytesIO(z.read(member))) as f:
        root = ET.fromstring(f.read("modelDescription.xml"))
    var = next(v for v in root.iter("ScalarVariable") if v.get("name") == name)
    return next(iter(var)).get("start")


def _add_rescaled(ssv: str, value: str) -> str:
    """A glider.ssv with a hand-written parameter 'rescaled' of value element ``value``."""
    return ssv.replace("</ssv:Parameters>", f'<ssv:Parameter name="rescaled">{value}</ssv:Parameter>'
                                            "</ssv:Parameters>", 1)


def test_what_the_package_holds(loop_ssp):
    sc, path = loop_ssp
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        ssd = z.read("SystemStructure.ssd").decode()
    assert names == ["SystemStructure.ssd", "resources/glider.ssv", "resources/squirrel_fmi2.fmu",
                     "resources/controller.ssv", "resources/glide_pi_controller.fmu"]
    # the literal prefixes libcosim matches, and the step it reads
    assert ssd.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription ')
    assert '<osp:FixedStepAlgorithm baseStepSize="0.01" />' in ssd and 'version="1.0"' in ssd
    glider = read_ssp(path).component("glider")
    assert glider.connectors["pitch"] == ("input", "Real", "rad") and glider.connectors["landed"][:2] == (
        "output", "Boolean")
    # no pitch: it comes from the controller; no Booleans (rescaled, strict): the FMU copy carries them as its
    # defaults, since fmpy reads an ssv:Boolean's text as true (issue 32)
    assert set(glider.parameters) == {"mass", "area", "chord", "rho", "g", "x0", "z0", "vx0", "vz0"}
    assert _fmu_start(path, "resources/squirrel_fmi2.fmu", "rescaled") == "false"
    assert _fmu_start(path, "resources/squirrel_fmi2.fmu", "vx0") == repr(sc.initial["vx"])


def test_user_text_stays_text_in_the_xml(tmp_path):
    # a user's species file whose name and citation hold markup, quotes and control characters
    f = tmp_path / "evil.toml"
    f.write_text('id = "evil"\nname = "a</ssd:System><x a=\\"1\\">&amp; \\u0001 \\u00e4"\n'
                 'source = "\\"quoted\\" ]]> <!-- -->"\n[data]\nconstant = [0.5, 0.3]\n', encoding="utf-8")
    path = build_ssp(str(f), tmp_path / "out")
    assert path == tmp_path / "out" / "evil.ssp"
    with zipfile.ZipFile(path) as z:
        from xml.etree import ElementTree as ET

        root = ET.fromstring(z.read("SystemStructure.ssd"))
    comp = root.find(f"{{{NS['ssd']}}}System/{{{NS['ssd']}}}Elements/{{{NS['ssd']}}}Component")
    assert 'a</ssd:System><x a="1">&amp; \ufffd \u00e4' in comp.get("description")
    assert '"quoted" ]]> <!-- -->' in comp.get("description")
    info = read_ssp(path)
    assert "rescaled" not in info.component("glider").parameters
    assert _fmu_start(path, info.component("glider").source, "rescaled") == "true"  # no sizes: rescaled
    r = run_ssp(path, 10, names=("vx", "vz"))  # libcosim's XML reader takes it as well
    assert len(r["vx"]) == 10


# ---------------------------------------------------------------------------------------------------------------
# FMI 3 and bad arguments


def test_fmi_3_is_refused_with_the_reason(tmp_path):
    with pytest.raises(ParameterError) as e:
        build_ssp("snake", tmp_path / "x.ssp", fmi=3)
    assert str(e.value) == FMI3_REFUSED and "SSP 1.0" in FMI3_REFUSED and "FMI 2" in FMI3_REFUSED
    with pytest.raises(ParameterError, match="fmi must be 2"):
        build_ssp("snake", tmp_path / "x.ssp", fmi=1)
    with pytest.raises(ParameterError, match="not a pitch angle"):
        build_ssp("snake", tmp_path / "x.ssp", pitch=2.0)
    with pytest.raises(ParameterError, match="zero speed"):
        build_ssp("snake", tmp_path / "x.ssp", launch=(0.0, 0.0))
    with pytest.raises(ParameterError, match="no stable equilibrium|no saddle"):
        build_ssp("constant", tmp_path / "x.ssp", controller=True)  # constant coefficients: no saddle
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------------------------------------------------------
# (c) the command line


@pytest.fixture
def glide(capsys, monkeypatch):
    """``glide ARGS`` through glidecore.cli.main with `glide ssp` registered (if main.py does not do it yet)."""
    from glidecore.cli import ssp as ssp_cli

    m = importlib.import_module("glidecore.cli.main")
    original = m.build_parser

    def build_parser():
        p = original()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        if "ssp" not in sub.choices:
            ssp_cli.add_parsers(sub)
        return p

    monkeypatch.setattr(m, "build_parser", build_parser)

    def run(*args):
        capsys.readouterr()
        try:
            code = m.main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
        out = capsys.readouterr()
        return code, out.out, out.err

    return run


def test_cli_writes_the_package_where_out_says(glide, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = glide("ssp", "build", "snake")
    assert code == 0, err
    assert Path(out.splitlines()[0]) == (tmp_path / "snake.ssp").resolve() and err == ""
    assert "glider (resources/snake_fmi2.fmu, FMI 2.0 for linux64/win64, 10 parameters in resources/glider.ssv)" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["snake.ssp"]
    # a folder (created), a file name in a new folder, JSON
    code, out, err = glide("ssp", "build", "snake", "--out", "runs/", "--pitch", "-1.5", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["path"].endswith("runs/snake.ssp") and d["components"][0]["parameters"]["pitch"] == math.radians(-1.5)
    code, out, err = glide("ssp", "build", "snake", "--out", "deep/er/glide.ssp", "--launch", "4", "-1")
    assert code == 0 and (tmp_path / "deep/er/glide.ssp").is_file()
    assert read_ssp(tmp_path / "deep/er/glide.ssp").component("glider").parameters["vz0"] == -1.0
    # nothing but the packages was written: no temporary files, no FMUs beside them
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert written == ["deep/er/glide.ssp", "runs/snake.ssp", "snake.ssp"]
    code, out, err = glide("ssp", "check", "deep/er/glide.ssp")
    assert code == 0 and "fine" in out and "glider" in out


@pytest.mark.parametrize("args, message", [
    (["nosuch"], r"unknown species 'nosuch'"),
    (["{w}/bad.toml"], r"id '\.\./\.\./victim' is not a valid name"),
    (["snake", "--fmi", "3"], r"--fmi 3: glide writes SSP 1\.0"),
    (["snake", "--out", "{w}/x.txt"], r"an SSP package is a file ending in \.ssp"),
    (["snake", "--out", "{w}/afile/x.ssp"], r"is a file, not a folder"),
    (["snake", "--pitch", "95"], r"--pitch 95 is not a pitch angle"),
    (["snake", "--launch", "0", "0"], r"zero speed"),
    (["snake", "--step", "-1"], r"step must be finite and positive"),
])
def test_cli_errors_are_one_line_with_exit_status_2(glide, tmp_path, args, message):
    (tmp_path / "bad.toml").write_text('id = "../../victim"\n[data]\nconstant = [0.5, 0.3]\n')
    (tmp_path / "afile").write_text("x")
    code, out, err = glide("ssp", "build", *[a.replace("{w}", str(tmp_path)) for a in args])
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and err.startswith("glide: error: ") and "Traceback" not in err
    assert re.search(message, err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "bad.toml"]  # nothing written
    assert not list(tmp_path.parent.glob("victim*"))


def test_cli_check_of_a_malformed_package(glide, snake_ssp, tmp_path):
    bad = tmp_path / "bad.ssp"
    _rewrite(snake_ssp, bad, "resources/glider.ssv", lambda t: t.replace('name="mass"', 'name="massx"'))
    code, out, err = glide("ssp", "check", bad)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "ssv:Parameter 'massx': the FMU has no variable 'massx'" in err
    code, out, err = glide("ssp", "check", tmp_path / "missing.ssp")
    assert code == 2 and "does not exist" in err


# ---------------------------------------------------------------------------------------------------------------
# (d) malformed and hand-edited packages


def _rewrite(src, dst, member, edit, extra=None, drop=()):
    """A copy of the zip ``src`` with ``member``'s text edited (and members added or dropped)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            if info.filename in drop:
                continue
            data = zin.read(info)
            if info.filename == member:
                data = edit(data.decode("utf-8")).encode("utf-8")
            zout.writestr(info, data)
        for name, data in (extra or {}).items():
            zout.writestr(name, data)
    return dst


SSD, GSSV = "SystemStructure.ssd", "resources/glider.ssv"

#: (name, member to edit, edit, regex of the error)
EDITS = [
    ("default namespace", SSD, lambda t: t.replace("ssd:", "").replace("xmlns:ssd=", "xmlns="),
     r"the default namespace is bound to the ssd namespace; libcosim reads element names with their prefixes"),
    ("SSP 2.0", SSD, lambda t: t.replace('version="1.0" name="snake"', 'version="2.0" name="snake"'),
     r"ssd:SystemStructureDescription: version '2\.0': glide and libcosim read SSP 1\.0"),
    ("DOCTYPE", SSD, lambda t: t.replace("?>\n", '?>\n<!DOCTYPE x [<!ENTITY a "aaaa">]>\n', 1), r"DOCTYPE"),
    ("not XML", SSD, lambda t: t.replace("</ssd:System>", "</ssd:Sys>"), r"not well-formed XML \(line \d+"),
    ("missing FMU", SSD, lambda t: t.replace('source="resources/snake_fmi2.fmu"', 'source="resources/gone.fmu"'),
     r"ssd:Component 'glider': source 'resources/gone\.fmu' is not an \.fmu inside the package"),
    ("FMU outside", SSD, lambda t: t.replace('source="resources/snake_fmi2.fmu"', 'source="../snake_fmi2.fmu"'),
     r"source '\.\./snake_fmi2\.fmu' is not an \.fmu inside"),
    ("bad component name", SSD, lambda t: t.replace('name="glider"', 'name="a b"'),
     r"ssd:Elements/ssd:Component #1: component name 'a b' is not a valid name"),
    ("unknown connector", SSD, lambda t: t.replace('<ssd:Connector name="x" ', '<ssd:Connector name="xx" '),
     r"ssd:Connector 'xx': the FMU 'resources/snake_fmi2\.fmu' has no variable 'xx'"),
    ("connector kind", SSD, lambda t: t.replace('name="pitch" kind="input"', 'name="pitch" kind="output"'),
     r"ssd:Connector 'pitch': kind 'output', but pitch is an input of the FMU"),
    ("connector type", SSD, lambda t: t.replace('<ssc:Boolean />', '<ssc:Real />', 1),
     r"ssd:Connector 'in_range': ssc:Real, but in_range is a Boolean variable"),
    ("typeless connector", SSD, lambda t: t.replace('<ssc:Real unit="m" />', '', 1),
     r"ssd:Connector 'x': needs one type element"),
    ("two bindings", SSD, lambda t: t.replace('<ssd:ParameterBinding source="resources/glider.ssv" />',
                                              '<ssd:ParameterBinding source="resources/glider.ssv" />' * 2),
     r"more than one ssd:ParameterBinding: libcosim applies only the first"),
    ("binding prefix", SSD, lambda t: t.replace('<ssd:ParameterBinding ', '<ssd:ParameterBinding prefix="glider." '),
     r"ssd:ParameterBinding: a prefix: libcosim ignores prefixes"),
    ("missing ssv", SSD, lambda t: t.replace('source="resources/glider.ssv"', 'source="resources/none.ssv"'),
     r"source 'resources/none\.ssv' is not a file inside the package"),
    ("negative step", SSD, lambda t: t.replace('baseStepSize="0.01"', 'baseStepSize="-0.01"'),
     r"osp:FixedStepAlgorithm: baseStepSize -0\.01 is not positive"),
    ("unknown algorithm", SSD, lambda t: t.replace("osp:FixedStepAlgorithm", "osp:EccoAlgorithm"),
     r"<osp:EccoAlgorithm>: libcosim knows osp:FixedStepAlgorithm only"),
    ("stop before start", SSD, lambda t: t.replace('stopTime="21.4"', 'stopTime="-1.0"'),
     r"ssd:DefaultExperiment: stopTime -1 is not after startTime 0"),
    ("subsystem", SSD, lambda t: t.replace("<ssd:Elements>", '<ssd:Elements><ssd:System name="sub"/>'),
     r"ssd:System 'sub': libcosim reads FMU components only"),
    ("unknown parameter", GSSV, lambda t: t.replace('name="mass"', 'name="massx"'),
     r"resources/glider\.ssv: ssv:ParameterSet/ssv:Parameters/ssv:Parameter 'massx': the FMU has no variable "
     r"'massx' \(libcosim would skip it with only a warning\)"),
    ("an output as parameter", GSSV, lambda t: t.replace('name="mass"', 'name="gamma"').replace('unit="kg"',
                                                                                               'unit="rad"'),
     r"ssv:Parameter 'gamma': gamma is an output of the FMU, not a parameter or input"),
    ("wrong type", GSSV, lambda t: _add_rescaled(t, '<ssv:Real value="0.0" />'),
     r"ssv:Parameter 'rescaled': ssv:Real for rescaled, a Boolean variable"),
    ("enumeration value", GSSV, lambda t: _add_rescaled(t, '<ssv:Enumeration value="a" />'),
     r"ssv:Parameter 'rescaled': ssv:Enumeration values are not read by libcosim \(it aborts on them\)"),
    ("NaN", GSSV, lambda t: re.sub(r'(name="mass".*?value=)"[^"]*"', r'\1"nan"', t, flags=re.S),
     r"ssv:Parameter 'mass'/ssv:Real: value 'nan' is not finite"),
    ("not a number", GSSV, lambda t: re.sub(r'(name="mass".*?value=)"[^"]*"', r'\1"heavy"', t, flags=re.S),
     r"ssv:Parameter 'mass'/ssv:Real: value 'heavy' is not a number"),
    ("unit", GSSV, lambda t: t.replace('unit="kg"', 'unit="g"'),
     r"ssv:Parameter 'mass'/ssv:Real: unit 'g', but the FMU's mass is in kg \(libcosim does not convert"),
    ("boolean", GSSV, lambda t: _add_rescaled(t, '<ssv:Boolean value="no" />'),
     r"ssv:Parameter 'rescaled'/ssv:Boolean: value 'no' is not true, false, 1 or 0"),
    ("set twice", GSSV, lambda t: t.replace("<ssv:Parameters>", '<ssv:Parameters><ssv:Parameter name="g">'
                                            '<ssv:Real value="9.8" /></ssv:Parameter>'),
     r"ssv:Parameter 'g': g is set twice"),
    ("ssv prefix", GSSV, lambda t: t.replace("ssv:", "v:").replace("xmlns:ssv=", "xmlns:v="),
     r"resources/glider\.ssv: prefix 'v' is bound to the ssv namespace"),
]


@pytest.mark.parametrize("name, member, edit, message", EDITS, ids=[e[0] for e in EDITS])
def test_a_hand_edited_package_is_refused_naming_the_element(snake_ssp, tmp_path, name, member, edit, message):
    bad = _rewrite(snake_ssp, tmp_path / "bad.ssp", member, edit)
    with pytest.raises(DataFileError) as e:
        read_ssp(bad)
    assert str(e.value).startswith(f"{bad}: "), str(e.value)
    assert re.search(message, str(e.value)), str(e.value)
    assert not list(tmp_path.glob("**/resources")), "nothing unpacked beside the file"


def test_connections_that_libcosim_cannot_make_are_refused(loop_ssp, tmp_path):
    sc, path = loop_ssp
    cases = [
        (lambda t: t.replace('endConnector="pitch"', 'endConnector="pitchx"'),
         r"ssd:Connection #2: endConnector 'pitchx' is not a connector of 'glider'"),
        (lambda t: t.replace('startElement="controller"', 'startElement="pilot"'),
         r"ssd:Connection #2: startElement 'pilot' is not a component of the system"),
        (lambda t: t.replace('startConnector="gamma"', 'startConnector="x"'),
         None),
        (lambda t: t.replace('startElement="glider" startConnector="gamma"',
                             'startElement="controller" startConnector="gamma"'),
         r"ssd:Connection #1: controller\.gamma is an input; a connection runs from an output to an input"),
        (lambda t: t.replace('startElement="glider" startConnector="gamma" endElement="controller" '
                             'endConnector="gamma"', 'startElement="glider" startConnector="alpha" '
                             'endElement="glider" endConnector="pitch"'),
         r"ssd:Connection #2: glider\.pitch is already fed by another connection"),
    ]
    for k, (edit, message) in enumerate(cases):
        bad = _rewrite(path, tmp_path / f"bad{k}.ssp", SSD, edit)
        if k == 2:  # x -> gamma: both Real, a legal (if silly) connection
            read_ssp(bad)
            continue
        with pytest.raises(DataFileError, match=message):
            read_ssp(bad)


def test_what_libcosim_does_with_packages_glide_refuses(snake_ssp, tmp_path):
    """Why `glide ssp check` exists: libcosim skips a parameter it cannot apply with only a warning, aborts the
    process on an enumeration value, and refuses an SSD without the ssd: prefix with no reason given."""
    cases = {
        "wrong type": (GSSV, lambda t: _add_rescaled(t, '<ssv:Real value="0.0" />')),
        "enumeration": (GSSV, lambda t: _add_rescaled(t, '<ssv:Enumeration value="a" />')),
        "default namespace": (SSD, lambda t: t.replace("ssd:", "").replace("xmlns:ssd=", "xmlns=")),
    }
    runs = {}
    for name, (member, edit) in cases.items():
        bad = _rewrite(snake_ssp, tmp_path / f"{name.replace(' ', '_')}.ssp", member, edit)
        with pytest.raises(DataFileError):
            read_ssp(bad)
        job = {"kind": "ssp", "ssp": str(bad), "steps": 3, "names": ["vx"], "step": None}
        runs[name] = subprocess.run([sys.executable, "-c", CHILD, json.dumps(job)], capture_output=True, text=True,
                                    timeout=120)
    r = runs["wrong type"]
    assert r.returncode == 0 and "[warning] SSP parameter set glider" in r.stdout and "glider:rescaled" in r.stdout
    assert runs["enumeration"].returncode < 0 and "Internal error" in runs["enumeration"].stderr  # SIGABRT
    r = runs["default namespace"]
    assert r.returncode == 1 and "Unable to create execution" in r.stderr


def _zip(path, members, symlink: str | None = None):
    items = members.items() if isinstance(members, dict) else members
    with zipfile.ZipFile(path, "w") as z:
        for name, data in items:
            info = zipfile.ZipInfo(name)
            if name == symlink:
                info.external_attr = (0o120777 << 16)
            z.writestr(info, data)
    return path


def test_the_archive_is_read_as_untrusted_data(snake_ssp, tmp_path, monkeypatch):
    import glidecore.ssp.read as ssp  # the reader holds its bounds

    with zipfile.ZipFile(snake_ssp) as z:
        good = {n: z.read(n) for n in z.namelist()}
    cases = [
        ("traversal", {**good, "../evil.txt": b"x"}, None, r"zip member '\.\./evil\.txt' is not a relative name"),
        ("absolute", {**good, "/tmp/evil.txt": b"x"}, None, r"zip member '/tmp/evil\.txt' is not a relative name"),
        ("backslash", {**good, "..\\evil.txt": b"x"}, None, r"is not a relative name"),
        ("drive", {**good, "C:evil.txt": b"x"}, None, r"is not a relative name"),
        ("symlink", {**good, "resources/link": b"/etc/passwd"}, "resources/link", r"is a symbolic link"),
        ("no ssd", {k: v for k, v in good.items() if k != SSD}, None, r"has no SystemStructure\.ssd at the top"),
        ("file and folder", {**good, "resources/glider.ssv/x": b"x"}, None, r"clashes with another member"),
        ("twice", [*good.items(), (GSSV, good[GSSV])], None, r"zip member 'resources/glider\.ssv' appears twice"),
    ]
    for name, members, link, message in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # zipfile warns of the duplicate name
            bad = _zip(tmp_path / f"{name}.ssp", members, link)
        with pytest.raises(DataFileError, match=message):
            read_ssp(bad)
    assert not (tmp_path.parent / "evil.txt").exists() and not Path("/tmp/evil.txt").exists()
    # not a zip, empty, a folder
    (tmp_path / "text.ssp").write_text("<ssd:SystemStructureDescription/>")
    with pytest.raises(DataFileError, match="is not a zip archive"):
        read_ssp(tmp_path / "text.ssp")
    (tmp_path / "empty.ssp").write_bytes(b"")
    with pytest.raises(DataFileError, match="is empty"):
        read_ssp(tmp_path / "empty.ssp")
    with pytest.raises(DataFileError, match="is a folder"):
        read_ssp(tmp_path)
    # a component that is not an FMU, an FMI 3 FMU
    bad = _zip(tmp_path / "notfmu.ssp", {**good, "resources/snake_fmi2.fmu": b"not a zip"})
    with pytest.raises(DataFileError, match=r"resources/snake_fmi2\.fmu is not a readable zip archive"):
        read_ssp(bad)
    fmu = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(good["resources/snake_fmi2.fmu"])) as src, zipfile.ZipFile(fmu, "w") as dst:
        for n in src.namelist():
            if not n.startswith("binaries/"):
                dst.writestr(n, src.read(n))
    bad = _zip(tmp_path / "nobinary.ssp", {**good, "resources/snake_fmi2.fmu": fmu.getvalue()})
    with pytest.raises(DataFileError, match=r"snake_fmi2\.fmu has no binaries/<platform>/glide_snake_\w+\.so, "
                                            r"\.dll or \.dylib: no host can load it"):
        read_ssp(bad)
    from glidecore.fmu import build_fmu

    fmi3 = build_fmu("snake", 3, tmp_path / "fmi3")
    bad = _zip(tmp_path / "fmi3.ssp", {**good, "resources/snake_fmi2.fmu": fmi3.read_bytes()})
    with pytest.raises(DataFileError, match=r"an FMI 3\.0 FMU; SSP 1\.0 and libcosim run FMI 2\.0 co-simulation"):
        read_ssp(bad)
    # bounded: members, unpacked size, XML size
    monkeypatch.setattr(ssp, "MAX_MEMBERS", 2)
    with pytest.raises(DataFileError, match="has 3 zip members, more than the 2 glide reads"):
        read_ssp(snake_ssp)
    monkeypatch.setattr(ssp, "MAX_MEMBERS", 1000)
    monkeypatch.setattr(ssp, "MAX_UNPACKED_BYTES", 100_000)
    with pytest.raises(DataFileError, match=r"unpacks to [\d.]+ MiB, more than the 0\.0954 MiB glide unpacks"):
        read_ssp(snake_ssp)
    monkeypatch.setattr(ssp, "MAX_UNPACKED_BYTES", 1024 * 2**20)
    monkeypatch.setattr(ssp, "MAX_XML_BYTES", 1000)
    with pytest.raises(DataFileError, match=r"SystemStructure\.ssd is [\d.]+ MiB, more than the 0\.000954 MiB"):
        read_ssp(snake_ssp)


def test_a_zip_member_that_lies_about_its_size_is_refused(snake_ssp, tmp_path):
    # the declared size in the central directory is small; the data unpack to more
    with zipfile.ZipFile(snake_ssp) as z:
        good = {n: z.read(n) for n in z.namelist()}
    path = _zip(tmp_path / "lies.ssp", {**good, "resources/big.bin": b"0" * 100_000})
    data = bytearray(path.read_bytes())
    name = b"resources/big.bin"
    entry = next(i for i in range(len(data)) if data[i:i + 4] == b"PK\x01\x02" and data[i + 46:i + 46 + len(name)]
                 == name)  # its central directory entry
    data[entry + 24:entry + 28] = (10).to_bytes(4, "little")  # uncompressed size: 10 bytes
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"resources/big\.bin"):
        read_ssp(path)


# ---------------------------------------------------------------------------------------------------------------
# (c) the same closed loop in every SSP importer (issue 32): fmpy.ssp and ecospy with their defaults

OTHER_IMPORTERS = r"""
import json, sys
job = json.loads(sys.argv[1])
out = {}
if job["tool"] == "fmpy":
    from fmpy.ssp.simulation import simulate_ssp
    r = simulate_ssp(job["ssp"], stop_time=job["stop"], step_size=job["step"])
    out = {"gamma": [float(v) for v in r["glider.gamma"]], "pitch": [float(v) for v in r["glider.pitch"]]}
else:
    import ctypes, os
    tbb = os.path.join(sys.prefix, "lib", "libtbb.so.12")  # ecospy's libecos needs TBB (pip install tbb)
    if os.path.exists(tbb):
        ctypes.CDLL(tbb, mode=ctypes.RTLD_GLOBAL)
    from ecospy import EcosSimulation
    sim = EcosSimulation(step_size=job["step"], ssp_path=job["ssp"])
    sim.init()  # the default initialization: no parameter set named
    gamma, pitch = [], []
    for _ in range(job["steps"]):
        sim.step()
        gamma.append(sim.get_real("glider::gamma"))
        pitch.append(sim.get_real("glider::pitch"))
    out = {"gamma": gamma, "pitch": pitch}
    sim.terminate()
print("RESULT " + json.dumps(out), flush=True)
from glidecore.fmu.process_exit import exit_process
exit_process(0)
"""




@pytest.mark.parametrize("tool", ["fmpy", "ecospy"])
@pytest.mark.slow
def test_the_closed_loop_is_the_same_in_fmpy_and_ecospy(loop_ssp, tool):
    """fmpy's SSP simulator ignores ParameterBindings and ecospy applies a parameter set only when named: the
    package's FMU copies carry its values as their defaults, so both hold the saddle as libcosim does (issue
    32: fmpy ended at 44.77 deg instead of the saddle's 33.15 deg). fmpy.ssp also feeds 0.0 to every input in
    the first step (gamma = 0, 33 deg off): the controller's conditional integration keeps that step from
    winding up its integral (it was 0.53 rad, and the glider left the saddle)."""
    if importlib.util.find_spec(tool) is None:  # not imported here: ecospy loads its native library at import
        pytest.skip(f"{tool} is not installed (pip install {tool})")
    sc, path = loop_ssp
    from glidecore.fmu.controller import design_pi

    design = design_pi(sc.species, sc.pitch.final_rad(), sc.expect["equilibrium"], sc.units, sc.step)
    n = int(round(sc.stop_time / sc.step))
    job = {"tool": tool, "ssp": str(path), "stop": sc.stop_time, "step": sc.step, "steps": n}
    r = subprocess.run([sys.executable, "-c", OTHER_IMPORTERS, json.dumps(job)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    assert math.degrees(design.gamma_ref) == pytest.approx(33.148, abs=1e-3)  # the saddle (issue 32)
    assert abs(out["gamma"][-1] - design.gamma_ref) < 2e-4, (math.degrees(out["gamma"][-1]), tool)
    assert max(abs(p) for p in out["pitch"]) > 0  # the controller acts: it is the closed loop
    # and the same run as libcosim's, step for step (the same FMUs, the same fixed step)
    ref = run_ssp(path, n)
    m = min(len(ref["gamma"]), len(out["gamma"]))
    assert m >= n - 1
    assert abs(out["gamma"][m - 1] - ref["gamma"][m - 1]) < 2e-4
