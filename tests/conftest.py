import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from glidecore.io.datadir import resolve_data_dir

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session", autouse=True)
def _fmu_cache_in_tmp(tmp_path_factory):
    """FMUs that the tests build through the cache go to a temporary folder, not the user's ~/.cache/glide."""
    old = os.environ.get("GLIDE_CACHE")
    os.environ["GLIDE_CACHE"] = str(tmp_path_factory.mktemp("glide_cache"))
    yield
    if old is None:
        os.environ.pop("GLIDE_CACHE", None)
    else:
        os.environ["GLIDE_CACHE"] = old


@pytest.fixture(scope="session", autouse=True)
def _templates_of_this_checkout():
    """Reports render with this checkout's templates/ (an editable install elsewhere maps glidecore.templates
    to its own checkout's folder, e.g. when the tests run in a git worktree)."""
    import glidecore.report.build as build

    old = build.template_dir
    build.template_dir = lambda: REPO / "templates"
    yield
    build.template_dir = old


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The data glide uses by default: the copy installed with the package."""
    return resolve_data_dir()


@dataclass
class CliResult:
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys, monkeypatch):
    """Run ``glide ARGS`` in this process through :func:`glidecore.cli.main`; returns (returncode, stdout,
    stderr). Environment changes go through ``env=``."""
    from glidecore.cli import main

    def run(*args, env=None):
        for k, v in (env or {}).items():
            monkeypatch.setenv(k, v)
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help, --version, usage errors
            code = exc.code if isinstance(exc.code, int) else 2
        out = capsys.readouterr()
        return CliResult(code, out.out, out.err)

    return run


@pytest.fixture
def run_cli():
    """Run the real console entry point in a subprocess (python -m glidecore.cli); returns CompletedProcess."""

    def run(*args, env=None, cwd=None):
        e = dict(os.environ)
        if env:
            e.update(env)
        return subprocess.run([sys.executable, "-m", "glidecore.cli", *map(str, args)], capture_output=True,
                              text=True, env=e, cwd=cwd or REPO)

    return run


def rad(deg):
    return np.deg2rad(deg)


#: every built-in species plus two individual trials (figure 7(d), (e))
ALL_SPECIES = ("squirrel", "snake", "chukar", "sugar_glider", "dragonfly", "flying_fish", "constant",
               "kinematic_squirrel", "squirrel_trial_22", "squirrel_trial_54")
_MODELS: dict = {}


def model(sid):
    """Coefficient model of a species, built once per test session."""
    from glidecore.species import get_species

    if sid not in _MODELS:
        _MODELS[sid] = get_species(sid).coefficients()
    return _MODELS[sid]


#: session fixtures whose tests run in one worker under pytest-xdist, so that each is built once per run
SHARED_FIXTURES = {"built_reports": "reports", "browser": "reports", "library_runs": "scenario-library"}


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist's own hook, which reads the groups into the test ids
def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``make test``, ``make check``: ``--dist loadgroup``) every test file runs in one
    worker (its module fixtures are built once), and the tests of the session's shared fixtures -- the built
    reports and the browser, the scenario library's runs -- in one worker (each is built once per run); a test
    marked ``xdist_group`` itself keeps its group (the CLI's report shares the report tests' cache)."""
    if not (getattr(config.option, "numprocesses", None) or hasattr(config, "workerinput")):
        return  # one process: nothing to group (a worker collects, so it is asked there)
    for item in items:
        if item.get_closest_marker("xdist_group"):  # a test that says where it belongs
            continue
        group = next((SHARED_FIXTURES[f] for f in item.fixturenames if f in SHARED_FIXTURES), None)
        item.add_marker(pytest.mark.xdist_group(group or item.nodeid.split("::")[0]))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    session.config._glide_exitstatus = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """End the test process around pythonfmu's exit-time use-after-free (glidecore/fmu/process_exit.py): the
    summary is printed by now; with an FMU binary loaded, leave with os._exit and the session's status."""
    from glidecore.fmu.process_exit import exit_process, fmu_binaries_loaded

    if fmu_binaries_loaded() and hasattr(config, "_glide_exitstatus"):
        exit_process(config._glide_exitstatus)


#: where browser tests save their screenshots (a test artefact; CI keeps the folder)
ARTIFACTS = Path(os.environ.get("GLIDE_TEST_ARTIFACTS", REPO / "test-artifacts"))
CHROMIUM = os.environ.get("GLIDE_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="session")
def browser():
    """Headless Chromium (Debian's package) driven by playwright. Without it the browser tests are skipped,
    unless GLIDE_REQUIRE_BROWSER=1 (set by .ci/run), which turns a missing browser into a failure."""
    why = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright, why = None, "the playwright package is not installed (pip install playwright)"
    if why is None and not Path(CHROMIUM).is_file():
        why = f"no Chromium at {CHROMIUM} (apt-get install chromium, or set GLIDE_CHROMIUM)"
    if why:
        if os.environ.get("GLIDE_REQUIRE_BROWSER") == "1":
            pytest.fail(f"browser tests required (GLIDE_REQUIRE_BROWSER=1) but {why}")
        pytest.skip(f"browser tests skipped: {why}; enable them with `pip install playwright` and "
                    "`apt-get install chromium`")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        try:
            yield b
        finally:
            b.close()


#: species whose reports the report tests build (every kind of page: folds, Hopf with orbits, a trial,
#: constant coefficients, a species without physical sizes)
REPORT_SPECIES = ("sugar_glider", "squirrel", "kinematic_squirrel", "squirrel_trial_54", "constant", "chukar")


@pytest.fixture(scope="session")
def built_reports(tmp_path_factory):
    """``glide report`` for REPORT_SPECIES into a temporary folder, two species at a time."""
    from glidecore.report import build_reports

    out = tmp_path_factory.mktemp("reports")
    build_reports(out, species=list(REPORT_SPECIES), jobs=2, progress=False)
    return out


@pytest.fixture(scope="session")
def library_runs(tmp_path_factory):
    """Every library scenario on each of its hosts on the Python-based FMUs, run once per test session:
    {(name, host): ScenarioResult}, with the CSVs and plots in ``library_runs.folder`` (test_scenarios checks
    each run; test_native_fmu compares the native FMUs' runs with these)."""
    from glidecore.scenarios.run import run_scenarios

    out = tmp_path_factory.mktemp("library_runs")
    results = run_scenarios(out_dir=out / "runs", fmu_folder=out / "fmus")
    runs = _Runs({(r.name, r.host): r for r in results})
    runs.folder = out / "runs"
    return runs


class _Runs(dict):
    folder = None
