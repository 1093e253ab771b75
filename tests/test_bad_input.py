"""Every bad-input case gives one clear message: a GlideError subclass in the API, exit 2 in the CLI."""

import shutil

import numpy as np
import pytest
import scipy.io

from glidecore import DataDirectoryError, DataFileError, UnknownSpeciesError, get_species, load_species_file
from glidecore.species import Species


@pytest.fixture
def data_copy(tmp_path, data_dir):
    """A scratch copy of the published data folder that tests may break."""
    dst = tmp_path / "data"
    shutil.copytree(data_dir, dst)
    for p in dst.rglob("*"):
        p.chmod(0o755 if p.is_dir() else 0o644)
    return dst


def fresh(sid):
    """A copy of a registered species with an empty model cache."""
    sp = get_species(sid)
    return Species(sp.id, sp.name, sp.latin, sp.citation, sp.recipe, sp.constant, sp.size_match)


SONG_CL = "coefficients/Song2008/cl_025mm.csv"


def _edit_lines(path, fn):
    lines = path.read_text().splitlines()
    path.write_text("\n".join(fn(lines)) + "\n")


CSV_CASES = {
    "non-numeric": (lambda L: L[:3] + ["-14.0, abc"] + L[4:], r"row 4, column 'coefficient': 'abc' is not a number"),
    "nan": (lambda L: L[:3] + ["-14.0, nan"] + L[4:], r"row 4.*not finite"),
    "inf": (lambda L: L[:3] + ["inf, 0.3"] + L[4:], r"row 4.*not finite"),
    "unsorted": (lambda L: [L[1], L[0]] + L[2:], r"not sorted.*sort the file"),
    "duplicate": (lambda L: L[:2] + [L[1]] + L[2:], r"duplicate angle of attack"),
    "missing column": (lambda L: L[:5] + ["-10.0"] + L[6:], r"row 6: expected 2 columns"),
    "too few points": (lambda L: L[:4], r"4 points.*fewer than the 6 a degree-5 spline needs"),
    "header": (lambda L: ["alpha,cl"] + L, r"without header"),
    "empty": (lambda L: [], r"file is empty"),
}


@pytest.mark.parametrize("case", CSV_CASES)
def test_malformed_two_column_csv(case, data_copy, run_cli):
    fn, msg = CSV_CASES[case]
    path = data_copy / SONG_CL
    _edit_lines(path, fn)
    with pytest.raises(DataFileError, match=msg) as exc:
        fresh("squirrel").coefficients(data_copy)
    assert str(path) in str(exc.value)
    r = run_cli("coefficients", "squirrel", "--data", data_copy)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and str(path) in r.stderr and r.stderr.startswith("glide: error:")


def test_missing_file(data_copy):
    (data_copy / SONG_CL).unlink()
    with pytest.raises(DataFileError, match="file does not exist"):
        fresh("squirrel").coefficients(data_copy)


def test_table_csv_missing_column(data_copy):
    path = data_copy / "coefficients/Nachtigall1974/F1_polar_10.1ms.csv"
    _edit_lines(path, lambda L: [L[0].replace("cw1", "xx")] + L[1:])
    with pytest.raises(DataFileError, match=r"missing column 'cd'"):
        fresh("sugar_glider").coefficients(data_copy)


def test_mat_file_without_expected_arrays(data_copy, run_cli):
    path = data_copy / "coefficients/Holden2014/aero_data_mod360.mat"
    m = scipy.io.loadmat(path)
    scipy.io.savemat(path, {"alpha": m["alpha"], "C_lift": m["C_lift"]})
    with pytest.raises(DataFileError, match=r"missing array 'C_drag'"):
        fresh("snake").coefficients(data_copy)
    r = run_cli("coefficients", "snake", "--data", data_copy)
    assert r.returncode == 2 and "C_drag" in r.stderr and "Traceback" not in r.stderr


def test_mat_file_with_nan_and_not_a_mat(data_copy):
    path = data_copy / "coefficients/Holden2014/aero_data_mod360.mat"
    m = scipy.io.loadmat(path)
    cd = m["C_drag"].copy()
    cd[0, 5] = np.nan
    scipy.io.savemat(path, {"alpha": m["alpha"], "C_lift": m["C_lift"], "C_drag": cd})
    with pytest.raises(DataFileError, match=r"'C_drag' has a non-finite value at index 5"):
        fresh("snake").coefficients(data_copy)
    path.write_text("not a mat file")
    with pytest.raises(DataFileError, match="not a readable MATLAB"):
        fresh("snake").coefficients(data_copy)


def test_unknown_species(run_cli):
    with pytest.raises(UnknownSpeciesError, match=r"valid ids are squirrel, snake.*did you mean 'squirrel'"):
        get_species("squirel")
    r = run_cli("coefficients", "sugarglider")
    assert r.returncode == 2 and "did you mean 'sugar_glider'" in r.stderr and "Traceback" not in r.stderr


def test_missing_data_folder(tmp_path, run_cli, monkeypatch):
    from glidecore import resolve_data_dir

    with pytest.raises(DataDirectoryError, match="given as data_dir/--data does not exist"):
        resolve_data_dir(tmp_path / "nope")
    monkeypatch.setenv("GLIDE_DATA", str(tmp_path / "nope"))
    with pytest.raises(DataDirectoryError, match="GLIDE_DATA"):
        resolve_data_dir()
    r = run_cli("coefficients", "snake", env={"GLIDE_DATA": str(tmp_path / "nope")})
    assert r.returncode == 2 and "GLIDE_DATA" in r.stderr and "Traceback" not in r.stderr
    # the constant species needs no data at all
    r = run_cli("coefficients", "constant", "--csv", env={"GLIDE_DATA": str(tmp_path / "nope")})
    assert r.returncode == 0 and r.stdout.startswith("alpha_deg,cl,cd")


def test_no_data_anywhere_names_all_three_places(tmp_path, monkeypatch):
    import glidecore.datadir as dd

    monkeypatch.delenv("GLIDE_DATA", raising=False)
    monkeypatch.setattr(dd, "DEFAULT_DATA_DIR", tmp_path / "absent")
    with pytest.raises(DataDirectoryError) as exc:
        dd.resolve_data_dir()
    msg = str(exc.value)
    assert "--data" in msg and "GLIDE_DATA" in msg and str(tmp_path / "absent") in msg


@pytest.mark.parametrize("args, msg", [
    (["--physical", "--mass", "0", "--chord", "0.1", "--area", "0.01"], "mass must be finite and positive"),
    (["--physical", "--mass", "0.1", "--chord", "-0.1", "--area", "0.01"], "chord must be finite and positive"),
    (["--physical", "--mass", "0.1", "--chord", "0.1", "--area", "0"], "area must be finite and positive"),
    (["--physical", "--mass", "0.1", "--chord", "0.1", "--area", "0.01", "--rho", "-1"], "air density"),
    (["--physical", "--epsilon", "0.02"], "--chord M is needed"),
    (["--physical", "--mass", "0.1", "--chord", "0.1"], "--area M2 is needed"),
    (["--t-max", "nan"], "t_max must be finite"),
])
def test_impossible_parameters_cli(args, msg, run_cli):
    r = run_cli("simulate", "chukar", "--pitch", "0", "--v0", "1", "0", *args)
    assert r.returncode == 2, r.stderr
    assert msg in r.stderr and "Traceback" not in r.stderr


def test_nan_velocity_and_out_of_range_pitch_cli(run_cli):
    r = run_cli("simulate", "snake", "--pitch", "0", "--v0", "nan", "0")
    assert r.returncode == 2 and "v0 must be finite" in r.stderr
    r = run_cli("simulate", "snake", "--pitch", "85", "--v0", "1", "0")
    assert r.returncode == 2 and "initial angle of attack 85 deg" in r.stderr


def test_user_species_file_errors(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text("alpha_deg,cl\n0,0.1\n10,0.5\n20,0.7\n30,0.8\n")
    with pytest.raises(DataFileError, match="missing column 'cd'"):
        load_species_file(p)
    t = tmp_path / "g.toml"
    t.write_text("[data]\n")
    with pytest.raises(DataFileError, match=r"\[data\] needs"):
        load_species_file(t)
    t.write_text("this is = = not toml")
    with pytest.raises(DataFileError, match="not valid TOML"):
        load_species_file(t)
    t.write_text('[data]\ntable = "g.csv"\n[fit]\ndegre = 3\n')
    with pytest.raises(DataFileError, match=r"unknown key\(s\) \['degre'\]"):
        load_species_file(t)
    t.write_text('[data]\ntable = "g.csv"\n[fit]\ndegree = 9\n')
    with pytest.raises(DataFileError, match="spline degree must be an integer from 1 to 5"):
        load_species_file(t)
    with pytest.raises(DataFileError, match="species file does not exist"):
        load_species_file(tmp_path / "none.toml")


def test_positive_drag_required(tmp_path):
    p = tmp_path / "neg.csv"
    p.write_text("alpha_deg,cl,cd\n" + "\n".join(f"{a},{0.05 * a},{0.1 - 0.01 * a}" for a in range(0, 40, 5)) + "\n")
    with pytest.raises(DataFileError, match="drag coefficient is not positive"):
        load_species_file(p)
