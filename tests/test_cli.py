"""The glide command line: output formats and help."""

import csv
import re
import io
import json

import numpy as np
import pytest

import glidecore
from glidecore import get_species, simulate


COMMANDS = ("species", "coefficients", "simulate", "kinematics", "report", "equilibria", "bifurcation",
            "linearize", "orbits", "basins", "manifolds", "uncertainty")


@pytest.mark.slow
def test_entry_point_help_and_version(run_cli):
    # the real entry point, in a subprocess: help, version, and an error's exit status
    r = run_cli("--help")
    assert r.returncode == 0 and all(cmd in r.stdout for cmd in COMMANDS)
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"glide {glidecore.__version__}"
    r = run_cli("coefficients", "sugarglider")
    assert r.returncode == 2 and r.stderr.startswith("glide: error:") and "Traceback" not in r.stderr


def test_help_explains_each_subcommand(cli):
    for cmd in COMMANDS:
        sub = cli(cmd, "--help")
        assert sub.returncode == 0 and "--data" in sub.stdout
        if cmd in ("equilibria", "bifurcation", "orbits", "basins", "manifolds"):
            assert "degrees" in sub.stdout and "JSON" in sub.stdout  # units and output documented


def test_data_option_before_or_after_the_command(cli, tmp_path):
    missing = tmp_path / "nowhere"
    for args in (("--data", missing, "coefficients", "snake"), ("coefficients", "snake", "--data", missing)):
        r = cli(*args)
        assert r.returncode == 2 and "nowhere" in r.stderr and "does not exist" in r.stderr, args
    # the option after the command wins over the one before it
    r = cli("--data", missing, "coefficients", "snake", "--csv", "--data", glidecore.resolve_data_dir())
    assert r.returncode == 0 and r.stdout.startswith("alpha_deg,cl,cd")


def test_species_json(cli):
    r = cli("species", "--json")
    rows = json.loads(r.stdout)
    assert [x["id"] for x in rows][:2] == ["squirrel", "snake"]
    snake = rows[1]
    assert snake["alpha_range_deg"] == pytest.approx([-10, 60])
    assert snake["recipe"]["degree"] == 2 and snake["physical"]["epsilon"] > 0


def test_coefficients_csv_matches_library(cli):
    r = cli("coefficients", "snake", "--csv", "--step", "5")
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert len(rows) == 15 and rows[0]["alpha_deg"] == "-10"
    m = get_species("snake").coefficients()
    a = np.deg2rad([float(x["alpha_deg"]) for x in rows])
    np.testing.assert_allclose([float(x["cl"]) for x in rows], m.cl(a), rtol=1e-9)
    np.testing.assert_allclose([float(x["dcd_dalpha_per_rad"]) for x in rows], m.cd(a, nu=1), rtol=1e-9, atol=1e-12)


def test_coefficients_json_has_data_and_recipe(cli):
    out = json.loads(cli("coefficients", "chukar", "--json").stdout)
    assert out["recipe"]["resample_deg"] == list(range(-10, 81, 10))
    assert out["data"]["lift"]["alpha_deg"] == pytest.approx(list(range(-10, 81, 10)))


def test_simulate_csv_matches_library(cli):
    r = cli("simulate", "squirrel", "--pitch", "2", "--v0", "0.8", "-0.1", "--t-max", "5", "--csv")
    assert r.returncode == 0
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert list(rows[0]) == ["t", "x", "z", "vx", "vz", "gamma_deg", "alpha_deg"]
    lib = simulate("squirrel", (0.8, -0.1), np.deg2rad(2.0), t_max=5.0)
    assert len(rows) == lib.t.size
    np.testing.assert_allclose([float(x["vz"]) for x in rows], lib.vz, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([float(x["alpha_deg"]) for x in rows], np.rad2deg(lib.alpha), rtol=1e-9)


def test_simulate_physical_text(cli):
    r = cli("simulate", "snake", "--pitch", "3", "--v0", "4", "-1", "--physical", "--height", "10")
    assert r.returncode == 0 and "stopped: ground" in r.stdout


@pytest.mark.slow  # a whole report of three species (the kinematic squirrel's pitch histories: minutes)
@pytest.mark.xdist_group("reports")  # beside the report tests: they take its kinematic squirrel from the cache
def test_report_renders_every_kind_of_species(cli, tmp_path):
    # a spline, a constant and a kinematic species: each must render, with its bifurcation section
    r = cli("report", "--out", tmp_path, "--species", "snake", "constant", "kinematic_squirrel")
    assert r.returncode == 0, r.stderr
    for sid in ("snake", "constant", "kinematic_squirrel"):
        html = (tmp_path / f"{sid}.html").read_text()
        assert "pitch bifurcation diagram" in html and "data:image/png;base64," in html
    assert "Hopf" in (tmp_path / "kinematic_squirrel.html").read_text()
    rows = json.loads((tmp_path / "species.json").read_text())
    kin = next(x for x in rows if x["id"] == "kinematic_squirrel")
    assert [round(h["pitch_deg"], 2) for h in kin["hopf"]] == [-0.76, 5.62, 6.17]


def test_a_bare_glide_prints_the_list_of_commands(cli):
    r = cli()
    assert r.returncode == 0 and r.stderr == ""
    assert "commands:" in r.stdout and all(f"\n    {cmd}" in r.stdout for cmd in COMMANDS)


def test_report_takes_the_species_positionally_and_with_species(cli, monkeypatch, tmp_path):
    import glidecore.report

    seen = []
    monkeypatch.setattr(glidecore.report, "build_reports", lambda out, species=None, **kw: seen.append(species) or [])
    for args, want in ((("snake", "chukar"), ["snake", "chukar"]), (("--species", "snake", "chukar"), ["snake", "chukar"]),
                       (("snake", "--species", "chukar"), ["snake", "chukar"]), ((), None)):
        r = cli("report", *args, "--out", tmp_path)
        assert r.returncode == 0, r.stderr
        assert seen.pop() == want, args


def test_help_names_the_documentation_without_a_path_of_a_build_tree(cli, monkeypatch, tmp_path):
    from glidecore.io import docs_links

    site = tmp_path / "clone" / "docs" / "_build" / "html"  # a clone whose site is built
    site.mkdir(parents=True)
    (site / "index.html").write_text("<html></html>")
    monkeypatch.setattr(docs_links, "_clone_site", lambda: site)
    monkeypatch.delenv(docs_links.ENV_VAR, raising=False)
    for cmd in ((), *((c,) for c in COMMANDS)):
        r = cli(*cmd, "--help")
        line = next(x for x in r.stdout.split("\n\n") if x.startswith("Documentation:"))
        assert "_build" not in line and str(tmp_path) not in line and "/" not in line.split("(")[1].split(")")[0][:1]
        assert re.search(r"\((guide/)?[\w-]+\.html\)", line), line


def test_the_vpd_title_names_the_species_by_its_display_name():
    import math

    from matplotlib.figure import Figure

    from glidecore.analysis.vpd import velocity_polar_diagram
    from glidecore.report.vpd_figure import draw_vpd

    d = velocity_polar_diagram("snake", math.radians(5), n_edge=2, n_takeoff=(2, 2), grid=31, orbits=False, trial=False)
    ax = draw_vpd(Figure().add_subplot(1, 1, 1), d)
    assert ax.get_title() == f"{get_species('snake').name}, pitch 5 deg" == "Flying snake (airfoil), pitch 5 deg"
