"""The house rules of glidecore's source (issue 35), checked by reading the code:

* no module imports an underscore name from another subpackage (within one subpackage it may);
* no module is over 600 lines and no function over 120;
* JSON is written by glidecore.io.jsonfile alone (besides the two writers that cannot import glidecore);
* one copy of the CSV readers' number test; the FMU runtime integrates without solve_ivp;
* the command line has one error exit: a failed task of ``glide design`` or ``glide uncertainty`` is printed by
  cli/main, as every other error, with exit status 1.
"""

from __future__ import annotations

import ast
import io
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "glidecore"

#: the limits of issue 35
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 120


def _modules():
    """(path, dotted name) of every module of glidecore."""
    for path in sorted(PKG.rglob("*.py")):
        parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        yield path, parts


def _unit(parts: list[str]) -> str:
    """The subpackage (or top-level module) of glidecore a dotted name belongs to; '' for the facade."""
    return parts[1] if len(parts) > 1 else ""


def _private(parts: list[str]) -> bool:
    return any(p.startswith("_") and not p.startswith("__") for p in parts[1:])


def private_imports(path: Path, parts: list[str]) -> list[str]:
    """Every underscore name (or module) that ``path`` (the module ``parts``) imports from another subpackage of
    glidecore, also as an attribute of an imported module (``linearize._x``)."""
    where = ".".join(parts)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = parts if path.name == "__init__.py" else parts[:-1]
    found, modules = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                target = here[:len(here) - node.level + 1] + (node.module.split(".") if node.module else [])
            elif node.module and node.module.split(".")[0] == "glidecore":
                target = node.module.split(".")
            else:
                continue
            for a in node.names:
                full = target + [a.name]
                if (PKG.parent.joinpath(*full).with_suffix(".py").is_file()
                        or PKG.parent.joinpath(*full).is_dir()):
                    modules[a.asname or a.name] = full
                if _private(full) and _unit(full) != _unit(parts):
                    found.append(f"{where}:{node.lineno}: from {'.'.join(target)} import {a.name}")
        elif isinstance(node, ast.Import):
            for a in node.names:
                full = a.name.split(".")
                if full[0] != "glidecore":
                    continue
                if _private(full) and _unit(full) != _unit(parts):
                    found.append(f"{where}:{node.lineno}: import {a.name}")
                if a.asname:
                    modules[a.asname] = full
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules:
            full = modules[node.value.id] + [node.attr]
            if _private(full) and _unit(full) != _unit(parts):
                found.append(f"{where}:{node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_no_private_name_crosses_subpackages():
    bad = [line for path, parts in _modules() for line in private_imports(path, parts)]
    assert not bad, "underscore names imported from another subpackage (make them public, or move them): " \
                    + "; ".join(bad)


def test_the_private_import_scan_finds_one(tmp_path):
    """The scan itself: a planted module that imports a private name across subpackages, one within its own
    subpackage and one through a module attribute."""
    fake = tmp_path / "glidecore" / "scenarios"
    fake.mkdir(parents=True)
    path = fake / "planted.py"
    path.write_text("from ..analysis.linearize import _pair_error, pair_error\nfrom .checks import _helper\n"
                    "from ..analysis import linearize\nx = linearize._private_thing\n", encoding="utf-8")
    found = private_imports(path, ["glidecore", "scenarios", "planted"])
    assert len(found) == 2 and "import _pair_error" in found[0] and "linearize._private_thing" in found[1], found


def sizes():
    """(modules over MAX_MODULE_LINES, functions over MAX_FUNCTION_LINES), each 'path[:line name] (n lines)'."""
    long_modules, long_functions = [], []
    for path, _ in _modules():
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(PKG.parent)
        n = len(text.splitlines())
        if n > MAX_MODULE_LINES:
            long_modules.append(f"{rel} ({n} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long_functions.append(f"{rel}:{node.lineno} {node.name} ({length} lines)")
    return long_modules, long_functions


def test_no_module_over_600_lines_and_no_function_over_120():
    long_modules, long_functions = sizes()
    assert not long_modules and not long_functions, \
        f"modules over {MAX_MODULE_LINES} lines: {long_modules}; functions over {MAX_FUNCTION_LINES}: {long_functions}"


#: the JSON writers outside glidecore.io.jsonfile, and why: the FMU runtime imports nothing outside itself
#: (every FMU carries it), and the Modelica runner runs in another Python, without glide
JSON_WRITERS_ALLOWED = {"glidecore/io/jsonfile.py", "glidecore/runtime/slave_common.py",
                        "glidecore/modelica/modelica_runner.py"}
_JSON_WRITE = re.compile(r"\bjson\s*\.\s*dumps?\s*\(|from\s+json\s+import\s+[^#\n]*\bdumps?\b")


def test_json_is_written_by_io_jsonfile_alone():
    bad = []
    for path, _ in _modules():
        rel = str(path.relative_to(PKG.parent))
        if rel in JSON_WRITERS_ALLOWED:
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if _JSON_WRITE.search(line.split("#")[0]):
                bad.append(f"{rel}:{n}: {line.strip()}")
    assert not bad, f"JSON written beside glidecore.io.jsonfile: {bad}"
    for rel in JSON_WRITERS_ALLOWED - {"glidecore/io/jsonfile.py"}:  # the exceptions still cannot import it
        assert "glidecore" not in {n.split(".")[0] for n in _imported(PKG.parent / rel)}, rel


def _imported(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            out.add("glidecore" if node.level else node.module or "")
    return out


def test_the_byte_identical_routes_through_io_jsonfile():
    """What the sweep's cells, the Modelica job and the design bench wrote with json.dumps is what
    io.jsonfile.dumps(..., nonfinite='keep') writes, NaN included."""
    import json

    import numpy as np

    from glidecore.io.jsonfile import dumps

    for obj, indent in [([1.25, -3.0000000001, 0.1], None), ([], None), ([float("nan")], None),
                        ({"sources": ["a/b.mo"], "times": [0.0, 0.5], "tolerance": 1e-13, "method": "DOP853"}, None),
                        ({"starts_4_feasible": 3, "speed": float("inf"), "x": np.float64(0.1)}, 1)]:
        assert dumps(obj, indent=indent, nonfinite="keep") == json.dumps(obj, indent=indent)


def test_one_number_test_for_the_csv_readers():
    from glidecore.analysis import trajectory_file
    from glidecore.io import datafiles

    assert trajectory_file.is_number is datafiles.is_number
    defs = [f"{p.relative_to(PKG.parent)}" for p, _ in _modules()
            if re.search(r"^def _?is_number\(", p.read_text(encoding="utf-8"), re.M)]
    assert defs == ["glidecore/io/datafiles.py"], defs
    assert [datafiles.is_number(t) for t in ("1", "-2.5e3", " 7 ", "alpha_deg", "", "t_s")] == \
        [True, True, True, False, False, False]


def test_the_fmu_runtime_integrates_without_solve_ivp():
    """runtime/ carries its own float DP5(4) (runtime/stepping.py): an FMU has numpy but no scipy, and the
    runtime may import nothing outside itself (docs/architecture.md)."""
    for path in sorted((PKG / "runtime").glob("*.py")):
        assert not any(n.split(".")[0] == "scipy" for n in _imported(path)), path
        calls = [n for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))) if isinstance(n, ast.Call)]
        assert not [c for c in calls if getattr(c.func, "id", getattr(c.func, "attr", "")) == "solve_ivp"], path


# --- one error exit ---------------------------------------------------------------------------------------------

def _run(argv):
    from glidecore.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _lost_worker(*args, **kwargs):
    from glidecore.analysis.tasks import TaskError

    raise TaskError("starts 1 of 2 failed: the Dask worker running it died")


@pytest.mark.parametrize("argv, patch", [
    (["design", "snake_takeoff", "--serial", "--json"], ("glidecore.design.run", "run_design")),
    (["uncertainty", "kinematic_squirrel", "--resamples", "20", "--serial", "--json"],
     ("glidecore.analysis.uncertainty", "bootstrap_kinematic")),
])
def test_a_failed_task_is_one_error_line_from_cli_main_and_exit_status_1(monkeypatch, argv, patch):
    import importlib

    monkeypatch.setattr(importlib.import_module(patch[0]), patch[1], _lost_worker)
    code, out, err = _run(argv)
    assert code == 1
    assert err == "glide: error: starts 1 of 2 failed: the Dask worker running it died\n"
    assert out == ""


def test_the_commands_print_no_error_lines_of_their_own():
    """Only cli/main prints 'glide: error:' for an exception (argparse's own errors, before a command runs, are
    one such line too: cli/common's Parser and the --box check of cli/figures)."""
    bad = []
    for path in sorted((PKG / "cli").glob("*.py")):
        if path.name == "main.py":
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(r"print\(\s*f?[\"']glide: error", line):
                bad.append(f"{path.name}:{n}: {line.strip()}")
    assert not bad, bad
