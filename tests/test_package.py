"""The package as a user gets it: data and templates inside it, layers that depend one way, a wheel that works
in any directory."""

import ast
import functools
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import glidecore
from glidecore.io.datadir import PACKAGE_DATA_DIR
from wheel_env import clean_env, install_wheel

PKG = Path(glidecore.__file__).resolve().parent
REPO = PKG.parent
SHARED = REPO.parent / "shared" / "data"

#: rank of each layer: a module may import only modules of its own rank or below (the compiled kernels below the
#: integration layer, which alone calls them)
RANKS = {"errors": 0, "checks": 0, "scaling": 0, "io": 0, "runtime": 0, "kernels": 1, "aero": 1, "integrate": 2,
         "species": 3,
         "simulation": 4, "trajectories": 4, "analysis": 5, "fmu": 6, "scenarios": 6, "ssp": 6,
         "modelica": 6, "design": 7,
         "report": 7, "cli": 8}


def _modules():
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG).with_suffix("")
        parts = [x for x in rel.parts if x != "__init__"]
        yield p, parts


def _imports(path: Path, parts: list[str]):
    """glidecore-internal modules imported by a file, as lists of name parts below glidecore."""
    tree = ast.parse(path.read_text())
    here = parts if path.name == "__init__.py" else parts[:-1]  # the package the file lives in
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)]
            elif node.module and node.module.split(".")[0] == "glidecore":
                base = []
            else:
                continue
            mod = base + (node.module.split(".") if node.module else [])
            if node.level and not node.module:  # from . import a, b
                yield from (mod + [a.name] for a in node.names)
            else:
                yield mod[1:] if not node.level else mod
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "glidecore":
                    yield a.name.split(".")[1:]


def _rank(parts):
    return RANKS.get(parts[0]) if parts else None


@functools.lru_cache(maxsize=1)
def _module_graph() -> dict:
    """Every glidecore module (dotted, below glidecore; "" the facade) -> the glidecore modules it imports anywhere
    in its file (inside functions too), from the AST as :func:`_imports` reads it: ``from P import n`` is an import
    of the module P.n when there is one, else of P."""
    known = {".".join(parts) for _, parts in _modules()}
    graph = {}
    for path, parts in _modules():
        here = parts if path.name == "__init__.py" else parts[:-1]
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                mod = node.module.split(".") if node.module else []
                if node.level:
                    base = here[:len(here) - (node.level - 1)] + mod
                elif mod[:1] == ["glidecore"]:
                    base = mod[1:]
                else:
                    continue
                for a in node.names:
                    sub = ".".join(base + [a.name])
                    out.add(sub if sub in known else ".".join(base))
            elif isinstance(node, ast.Import):
                out |= {".".join(a.name.split(".")[1:]) for a in node.names if a.name.split(".")[0] == "glidecore"}
        graph[".".join(parts)] = out - {".".join(parts)}
    return graph


def _cycles(graph: dict) -> list[list[str]]:
    """The import cycles of ``graph``: one cycle (a list of modules, the first again at the end) through each of
    its strongly connected components with more than one module (Tarjan's algorithm)."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    cycles = []
    for comp in comps:  # a shortest way back to the component's first module, within the component
        start = min(comp)
        prev, todo = {start: None}, [start]
        while todo:
            v = todo.pop(0)
            nxt = sorted(w for w in graph[v] if w in comp)
            if start in nxt:
                way = [v]
                while prev[way[-1]] is not None:
                    way.append(prev[way[-1]])
                cycles.append(way[::-1] + [start])
                break
            for w in nxt:
                if w not in prev:
                    prev[w] = v
                    todo.append(w)
    return cycles


def test_no_import_cycle():
    """No circle of imports between glidecore's modules, counting the lazy imports inside functions (a circle that
    only lazy imports close still ties its modules into one: none can be read, tested or moved alone)."""
    cycles = _cycles(_module_graph())
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_cycles():
    """_cycles on planted graphs: a circle closed by one edge, two separate circles, a self-free chain."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    found = _cycles({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c"}})
    assert sorted(map(tuple, found)) == [("a", "b", "a"), ("c", "d", "e", "c")]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_dependencies_point_one_way():
    """cli -> report -> scenarios, fmu -> analysis -> simulation -> species -> aero -> runtime, io: never upwards, and the command modules
    of the CLI do not import each other."""
    bad = []
    for path, parts in _modules():
        if not parts:
            continue  # glidecore/__init__.py: the facade, which imports lazily from every layer
        src = _rank(parts)
        for target in _imports(path, parts):
            t = _rank(target)
            if t is not None and src is not None and t > src:
                bad.append(f"{'.'.join(parts)} imports {'.'.join(target)}")
            if parts[0] == "cli" and target[:1] == ["cli"] and len(parts) > 1 and parts[1] in ("commands", "dynamics") \
                    and target[1:2] and target[1] in ("commands", "dynamics"):
                bad.append(f"{'.'.join(parts)} imports {'.'.join(target)}")
    assert not bad, bad
    assert {p[0] for _, p in _modules() if p} <= set(RANKS) | {"data"}


#: what only the integration layer may write: a solve_ivp call, an event made terminal, a many-glide or RK4 solver
_INTEGRATION = re.compile(r"\bsolve_ivp\s*\(|\.terminal\s*=|\bsolve_(many|glides)\s*\(|\bensemble\s*\(|def _rk4|"
                          r"RTOL\s*=\s*1e")


def test_every_integration_goes_through_the_integration_layer():
    """No module outside glidecore/integrate/ calls solve_ivp, makes an event terminal, defines an RK4 loop or sets
    its own tolerance numbers; the many-glide solvers are called only through glidecore.integrate (the FMU
    runtime, which carries its own float DP5(4) and may import nothing outside itself, keeps its tolerance; the
    compiled kernels, glidecore/kernels/, are the C half of the layer's loops)."""
    bad = []
    for path, parts in _modules():
        if parts[:1] in (["integrate"], ["runtime"], ["kernels"]):
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#")[0]
            if _INTEGRATION.search(code) and not re.search(r"dop853\.solve_(many|glides)|rk4\.ensemble", code):
                bad.append(f"{path.relative_to(PKG)}:{n}: {line.strip()}")
    assert not bad, bad
    # and the calls to the many-glide solvers name the layer's modules
    users = [p for p, parts in _modules() if parts[:1] != ["integrate"]
             and re.search(r"solve_(many|glides)\(", p.read_text())]
    assert users and all("from ..integrate import" in p.read_text() or "from .integrate import" in p.read_text()
                         for p in users), users


#: the kernels' integrators, the entry points of glidecore/kernels/__init__.py that run a compiled loop (each calls
#: a ``glide_*`` function of the kernel library): the pitch-history fit's RK4 drive, the orbit solver's variational
#: right-hand side and its flow, the basins' RK4 ensemble, DOP853 on many glides
KERNEL_INTEGRATORS = ("drive_rk4", "orbit_rhs", "orbit_flow", "rk4_ensemble", "dop853_glides")


def test_only_the_integration_layer_calls_the_kernels_integrators():
    """glidecore/integrate/ alone picks between a compiled kernel and the Python loop (its backend): no module
    outside it (and outside glidecore/kernels/ itself) names a kernel integrator, as an attribute
    (``kernels.orbit_flow``), an imported name or a string (``getattr``); and KERNEL_INTEGRATORS lists every
    public function of the kernels that calls into the library."""
    tree = ast.parse((PKG / "kernels" / "__init__.py").read_text())
    calling = {f.name for f in tree.body if isinstance(f, ast.FunctionDef) and not f.name.startswith("_")
               and any(isinstance(n, ast.Attribute) and n.attr.startswith("glide_") for n in ast.walk(f))}
    assert calling == set(KERNEL_INTEGRATORS), calling
    bad = []
    for path, parts in _modules():
        if parts[:1] in (["integrate"], ["kernels"]):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Attribute):
                names = [node.attr]
            elif isinstance(node, ast.Name):
                names = [node.id]
            elif isinstance(node, ast.alias):
                names = [node.name, node.asname]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                names = [node.value]
            hit = sorted(set(names) & set(KERNEL_INTEGRATORS))
            if hit:
                bad.append(f"{path.relative_to(PKG)}:{node.lineno}: {', '.join(hit)}")
    assert not bad, bad


def _structure():
    """docs/structure.py, the script that draws the layers' imports (docs/structure.svg)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("glide_structure_drawing", REPO / "docs" / "structure.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_structure_drawing_is_current_and_every_arrow_points_down():
    """docs/structure.svg is what docs/structure.py draws from today's code (else: run ``python
    docs/structure.py``); its arrows are the layers' imports as this file's module graph has them; none runs up
    (RANKS) and none closes a circle (the drawing's rows exist)."""
    drawing = _structure()
    edges = drawing.layers(PKG)
    mine = {}
    for module, targets in _module_graph().items():
        if module:  # (the facade is not drawn)
            layer = module.split(".")[0]
            mine.setdefault(layer, set()).update(t.split(".")[0] for t in targets if t and t.split(".")[0] != layer)
    assert edges == mine
    up = [f"{a} -> {b}" for a in edges for b in edges[a] if RANKS[b] > RANKS[a]]
    assert not up, up
    rows = drawing.rows(edges)
    assert sorted(n for r in rows for n in r) == sorted(edges)
    assert all(max(i for i, r in enumerate(rows) if b in r) < i for i, r in enumerate(rows) for a in r
               for b in edges[a])
    assert (REPO / "docs" / "structure.svg").read_text() == drawing.svg(edges), "run: python docs/structure.py"


def test_the_structure_drawing_refuses_a_circle():
    drawing = _structure()
    with pytest.raises(ValueError, match="import circle between layers: a -> b -> c -> a"):
        drawing.rows({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})
    assert drawing.rows({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == [["c"], ["b"], ["a"]]


def test_every_subpackage_and_its_sources_go_into_the_wheel():
    """pyproject lists the packages by name (templates/ and fmu_src/ are mapped into glidecore): a new subpackage
    missing from the list would import here, in the source tree, and be missing from every installed glide."""
    import tomllib

    conf = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(conf["packages"])
    found = {"glidecore." + ".".join(p.parent.relative_to(PKG).parts) if p.parent != PKG else "glidecore"
             for p in PKG.rglob("__init__.py") if "__pycache__" not in p.parts and p.parent.name != "data"}
    found = {f for f in found if not f.startswith(("glidecore.templates", "glidecore.fmu_src"))}
    assert found <= listed, f"packages missing from pyproject.toml: {sorted(found - listed)}"
    # the C sources of the kernels travel with them
    assert "*.c" in conf["package-data"]["glidecore.kernels"]


def test_system_module_runs_without_glidecore(tmp_path):
    """An FMU carries a copy of the runtime package: it must import with numpy alone, outside glidecore."""
    shutil.copytree(PKG / "runtime", tmp_path / "rt_copy", ignore=shutil.ignore_patterns("__pycache__"))
    code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r}); from rt_copy import system; import numpy as np\n"
            "class C:\n"
            "    alpha_range = (-1.0, 1.0)\n"
            "    def clcd(self, a, outside='raise'):\n"
            "        return 0.5 + 0 * np.asarray(a), 0.1 + 0 * np.asarray(a)\n"
            "s = system.GlideSystem(C())\n"
            "print(s.rhs(0.0, [0.0, 0.0, 1.0, 0.0]).tolist())\n"
            "try:\n"
            "    s.set_pitch(3.0)\n"
            "except ValueError as e:\n"
            "    print(type(e).__name__, e)\n")
    r = subprocess.run([sys.executable, "-I", "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert json.loads(lines[0]) == [1.0, 0.0, -0.1, -0.5]  # x' = vx, z' = vz, vx' = -v (CL vz + CD vx), vz' = v (CL vx - CD vz) - 1
    assert lines[1].startswith("ParameterError pitch = 171.887 deg is beyond +-90 deg")
    # what each module of the runtime package may import besides itself: stepping and the errors nothing, and
    # slave_common no numpy (a slave reports a missing numpy through it); ctypes: the shim's refusal flag
    # (glidecore/fmu/shim.py)
    allowed_by_module = {"__init__.py": set(), "errors.py": set(), "stepping.py": set(),
                         "slave_common.py": {"ctypes", "hashlib", "json", "os", "re", "sys"}, "system.py": {"numpy"},
                         "tables.py": {"numpy"}, "core.py": {"json", "os"},
                         "reynolds.py": {"hashlib", "numpy"}}  # hashlib: the family tables' digest
    found = sorted(p.name for p in (PKG / "runtime").glob("*.py"))
    assert found == sorted(allowed_by_module), "a new runtime module: give it its allow-list here"
    for name in found:
        module, allowed = f"runtime/{name}", allowed_by_module[name]
        tree = ast.parse((PKG / module).read_text())
        imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        imported |= {n.module.split(".")[0] for n in ast.walk(tree)
                     if isinstance(n, ast.ImportFrom) and n.level == 0 and n.module != "__future__"}
        assert imported <= allowed | {"bisect", "math"}, (module, imported)
        beyond = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level > 1]
        assert not beyond, (module, beyond)  # within the runtime package only: it is copied whole into FMUs


@pytest.mark.skipif(not SHARED.is_dir(), reason="no ../shared/data beside the repository to compare with")
def test_packaged_data_are_the_published_files():
    published = sorted(p.relative_to(SHARED) for p in SHARED.rglob("*") if p.is_file())
    assert published
    for rel in published:
        if rel.name == "README.md":
            continue  # the package's README adds the recipes of the species glide registers beyond the paper's
        assert (PACKAGE_DATA_DIR / rel).read_bytes() == (SHARED / rel).read_bytes(), rel
    packaged = sorted(p.relative_to(PACKAGE_DATA_DIR) for p in PACKAGE_DATA_DIR.rglob("*") if p.is_file())
    assert packaged == published


def test_every_data_file_is_used_or_documented():
    readme = (PACKAGE_DATA_DIR / "README.md").read_text()
    for p in PACKAGE_DATA_DIR.rglob("*"):
        if p.is_file() and p.name != "README.md":
            assert p.name.split("_")[0] in readme or p.parent.name in readme, p


@pytest.mark.slow  # three species' reports
def test_json_and_reports_name_no_absolute_path(cli, tmp_path):
    user = tmp_path / "glider.csv"
    user.write_text("alpha_deg,cl,cd\n" + "\n".join(f"{a},{0.02 * a + 0.1},{0.1 + 0.0004 * a * a}"
                                                     for a in range(-10, 41, 5)) + "\n")
    forbidden = [str(REPO), str(PACKAGE_DATA_DIR), str(tmp_path), str(Path.home())]
    r = cli("species", "--json")
    assert r.returncode == 0
    rows = json.loads(r.stdout)
    assert rows[0]["files"] == ["coefficients/Song2008/cl_025mm.csv", "coefficients/Song2008/cd_025mm.csv"]
    r2 = cli("coefficients", user, "--json")
    out = tmp_path / "out"
    r3 = cli("report", "--out", out, "--species", "snake", "squirrel_trial_54", user)  # digitised, filmed, a user file
    assert r2.returncode == 0 and r3.returncode == 0, r3.stderr
    texts = [r.stdout, r2.stdout] + [p.read_text() for p in out.rglob("*") if p.suffix in (".html", ".json", ".csv")]
    for text in texts:
        for f in forbidden:
            assert f not in text
    assert "glider.csv" in (out / "glider.html").read_text()


@pytest.mark.slow
def test_plotting_leaves_matplotlib_alone():
    code = ("import sys, matplotlib\n"
            "before = dict.__getitem__(matplotlib.rcParams, 'backend')  # without resolving it\n"
            "from glidecore.report import plotting, species_figures\n"
            "from glidecore import get_species\n"
            "sp = get_species('snake')\n"
            "png = plotting.figure_png(species_figures.coefficient_figure(sp, sp.coefficients()))\n"
            "assert png[:4] == b'\\x89PNG'\n"
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'  # (python-control would)\n"
            "assert dict.__getitem__(matplotlib.rcParams, 'backend') == before\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.wheel
def test_wheel_installs_and_runs_anywhere(tmp_path):
    """pip wheel, install into a fresh virtual environment, run glide from another directory.

    The fresh environment borrows the test environment's third-party packages through a .pth file (so the
    test needs no network and takes seconds); glidecore itself comes from the wheel only.
    """
    w = install_wheel(tmp_path)
    whl, names, env_dir, py = w.wheel, w.names, w.env_dir, w.python
    assert {n.split("/")[0] for n in names} == {"glidecore", f"{whl.name.split('-')[0]}-{whl.name.split('-')[1]}.dist-info"}
    for needed in ("glidecore/data/scaling/epsilon.csv", "glidecore/data/README.md", "glidecore/species/builtin.toml",
                   "glidecore/templates/species.html.j2", "glidecore/templates/index.html.j2",
                   "glidecore/data/kinematics/Bahlman2013/bahlman2013_rsif20120794_supp2.xls"):
        assert needed in names, needed

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = clean_env(GLIDE_CACHE=str(tmp_path / "fmu_cache"))  # scenarios build FMUs: not into the user's cache
    glide = str(env_dir / "bin" / "glide")

    def run(*args):
        res = subprocess.run([glide, *map(str, args)], cwd=elsewhere, capture_output=True, text=True, env=env)
        assert res.returncode == 0, (args, res.stderr)
        return res.stdout

    where = subprocess.run([str(py), "-c", "import glidecore; print(glidecore.__file__)"], cwd=elsewhere,
                           capture_output=True, text=True, env=env).stdout
    assert where.startswith(str(env_dir)), where  # the wheel's glidecore, not the repository's
    assert run("--version").strip() == f"glide {glidecore.__version__}"
    rows = json.loads(run("species", "--json"))
    assert len(rows) == len(glidecore.species_ids()) and rows[1]["id"] == "snake"
    assert "stopped:" in run("simulate", "snake", "--pitch", "5", "--v0", "1", "0")
    run("report", "--out", "OUT", "--species", "snake", "constant")
    for f in ("snake.html", "constant.html", "index.html", "species.json"):
        assert (elsewhere / "OUT" / f).stat().st_size > 0
    # the FMU sources come with the wheel: build one there, validate and run it with that environment's Python
    run("fmu", "build", "snake", "--fmi", "2", "--out", "FMU")
    code = ("from fmpy import simulate_fmu; from fmpy.validation import validate_fmu\n"
            "assert validate_fmu('FMU/snake_fmi2.fmu') == []\n"
            "r = simulate_fmu('FMU/snake_fmi2.fmu', stop_time=1.0, output_interval=0.1, output=['x'])\n"
            "print(len(r), r['x'][-1] > 0)")
    out = subprocess.run([str(py), "-c", code], cwd=elsewhere, capture_output=True, text=True, env=env)
    assert out.returncode == 0 and out.stdout.split() == ["11", "True"], out.stderr
    # the velocity polar diagram, a figure and a scenario, all from the wheel
    assert "wrote" in run("vpd", "snake", "--pitch", "5", "--n-edge", "4", "--out", "VPD/snake.svg")
    assert "<text" in (elsewhere / "VPD" / "snake.svg").read_text()
    listing = json.loads(run("figures", "--only", "2", "--out", "FIG", "--format", "png", "--json"))
    assert listing["figures"][0]["files"] == ["fig2.png"] and (elsewhere / "FIG" / "fig2.png").stat().st_size > 0
    assert json.loads(run("scenarios", "run", "settle_constant", "--host", "fmpy", "--json", "--out", "RUNS"))[
        "scenarios"][0]["passed"]


def test_facade_names_are_the_functions_not_the_modules():
    """A lazily exported name must not be shadowed by a submodule of the same name once that is imported."""
    import importlib
    import types

    for sub in ("simulation", "trajectories", "runtime.system", "analysis.basins", "analysis.equilibria"):
        importlib.import_module(f"glidecore.{sub}")
    for name in glidecore.__all__:
        assert not isinstance(getattr(glidecore, name), types.ModuleType), name
    from glidecore import analysis

    for name in analysis.__all__:
        assert not isinstance(getattr(analysis, name), types.ModuleType), name
    assert glidecore.simulate.__module__ == "glidecore.simulation"
