"""Solver polars as species (issue 33): XFOIL 6.99, XFLR5 6.61 and NeuralFoil CSVs read by content, their
header's conditions kept, their non-converged gaps kept and stated, families sorted by Reynolds number, and
bad or truncated files refused in one line naming the file and the line.

The files in tests/data/solver_polars are in the programs' exact layouts (make_solver_polars.py there); every
check of the numbers reads the file independently (numpy), not through glide's reader."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from glidecore import load_species_file
from glidecore.errors import DataFileError
from glidecore.io.polars import find_gaps, polar_member, read_polar, read_polar_family, sniff_polar

HERE = Path(__file__).parent / "data" / "solver_polars"
XFOIL = HERE / "naca0012_xfoil699.pol"
XFLR5 = HERE / "sd7003_xflr5_661.txt"
T2 = HERE / "sd7003_t2.txt"
CSV = HERE / "naca0012_neuralfoil.csv"
FAMILY = HERE / "family"


def loadtxt(path, skip):
    """The numeric rows of a polar by numpy alone: all columns."""
    return np.loadtxt(path, skiprows=skip, ndmin=2)


def test_xfoil_699_header_points_and_its_gap():
    p = read_polar(XFOIL)
    assert (p.tool, p.version, p.airfoil, p.polar_type) == ("XFOIL", "6.99", "NACA 0012", 1)
    assert (p.reynolds, p.mach, p.ncrit) == (2e5, 0.0, 9.0)
    rows = loadtxt(XFOIL, 12)
    assert rows.shape[1] == 7
    # the file holds the sweep 0..15 deg and then 0..-5 deg: alpha 0 twice with the same numbers
    a, idx = np.unique(rows[:, 0], return_index=True)
    assert rows.shape[0] == a.size + 1 and p.duplicates_dropped == 1
    np.testing.assert_array_equal(p.alpha_deg, a)
    np.testing.assert_array_equal(p.cl, rows[idx, 1])
    np.testing.assert_array_equal(p.cd, rows[idx, 2])
    # 10.5, 11 and 11.5 deg did not converge: one gap, kept, with its angles
    assert p.step_deg == 0.5
    assert [(g.lo_deg, g.hi_deg, g.missing) for g in p.gaps] == [(10.0, 12.0, 3)]
    assert p.data_kind == "computed" and p.metadata()["data_kind"] == "computed"


def test_xflr5_661_twelve_numbers_under_ten_names():
    text = XFLR5.read_text().splitlines()
    names = text[9].replace("Top Xtr", "Top_Xtr").replace("Bot Xtr", "Bot_Xtr").split()
    assert len(names) == 10 and all(len(r.split()) == 12 for r in text[11:] if r.strip())
    p = read_polar(XFLR5)
    assert (p.tool, p.version, p.airfoil, p.reynolds, p.mach, p.ncrit) == ("XFLR5", "6.61", "SD7003", 1e5, 0.0, 9.0)
    rows = loadtxt(XFLR5, 11)
    np.testing.assert_array_equal(p.alpha_deg, rows[:, 0])
    np.testing.assert_array_equal(p.cl, rows[:, 1])
    np.testing.assert_array_equal(p.cd, rows[:, 2])
    assert [(g.lo_deg, g.hi_deg, g.missing) for g in p.gaps] == [(6.0, 7.0, 1)]


def test_xflr5_t2_polar_says_its_reynolds_number_is_re_sqrt_cl():
    p = read_polar(T2)
    assert p.polar_type == 2 and p.reynolds == 1e5
    assert p.metadata()["reynolds_meaning"].startswith("Re sqrt(CL)")


def test_xfoil_with_two_ncrit_values_and_older_column_names(tmp_path):
    """XFOIL builds that write Ncrit of top and bottom, and the 6.9x header without the program line."""
    lines = XFOIL.read_text().splitlines()
    lines[8] = lines[8] + "   9.000"
    lines[1] = " "
    f = tmp_path / "polar.txt"
    f.write_text("\n".join(lines) + "\n")
    p = read_polar(f)
    assert p.tool == "XFOIL format" and p.version is None and p.ncrit == 9.0 and p.reynolds == 2e5


def test_neuralfoil_csv_is_a_family_in_one_file():
    import csv

    with open(CSV) as fh:
        rows = list(csv.DictReader(fh))
    with pytest.raises(DataFileError, match="2 Reynolds numbers"):
        read_polar(CSV)
    fam = read_polar_family(CSV)
    assert [m.reynolds for m in fam] == [1e5, 2e5]
    for m in fam:
        mine = [r for r in rows if float(r["Re"]) == m.reynolds]
        np.testing.assert_array_equal(m.alpha_deg, [float(r["alpha"]) for r in mine])
        np.testing.assert_array_equal(m.cd, [float(r["CD"]) for r in mine])
        assert m.mach == 0.0 and m.metadata()["min_analysis_confidence"] == min(
            float(r["analysis_confidence"]) for r in mine)
    assert polar_member(CSV, 2e5).reynolds == 2e5


def test_a_folder_is_a_family_sorted_by_reynolds_number_without_the_coordinates():
    fam = read_polar_family(FAMILY)
    assert [m.reynolds for m in fam] == [6e4, 1e5, 2e5]
    assert all(m.airfoil == "SD7003" for m in fam) and all(m.path.suffix == ".txt" for m in fam)
    assert sniff_polar(FAMILY / "sd7003.dat") is None
    listed = read_polar_family(sorted(FAMILY.glob("*.txt"), reverse=True))
    assert [m.reynolds for m in listed] == [6e4, 1e5, 2e5]


def test_families_of_mixed_airfoils_or_one_reynolds_number_twice_are_refused(tmp_path):
    shutil.copy(FAMILY / "SD7003_T1_Re0.100_M0.00_N9.0.txt", tmp_path / "a.txt")
    shutil.copy(FAMILY / "SD7003_T1_Re0.100_M0.00_N9.0.txt", tmp_path / "b.txt")
    with pytest.raises(DataFileError, match="same Reynolds number 100000"):
        read_polar_family(tmp_path)
    (tmp_path / "b.txt").unlink()
    shutil.copy(XFOIL, tmp_path / "c.pol")
    with pytest.raises(DataFileError, match="different airfoils"):
        read_polar_family(tmp_path)
    (tmp_path / "c.pol").unlink()
    shutil.copy(T2, tmp_path / "t2.txt")  # its 'Re' is Re sqrt(CL): no chord Reynolds number to order by
    with pytest.raises(DataFileError, match="type 2 polar .* a Reynolds family takes type 1"):
        read_polar_family(tmp_path)


@pytest.mark.parametrize("suffix", [".pol", ".txt", ".dat", ".csv", ""])
def test_detected_by_content_whatever_the_suffix(tmp_path, suffix):
    f = tmp_path / f"naca{suffix}"
    shutil.copy(XFOIL, f)
    sp = load_species_file(f)
    assert sp.recipe.kind == "polar" and sp.kind == "airfoil" and sp.metadata["data_kind"] == "computed"
    d = sp.as_dict()
    assert d["polar"]["reynolds"] == 2e5 and d["curves"]["analysed"] == "section polar"
    assert sp.coefficients().alpha_range_deg == pytest.approx((-5.0, 15.0), abs=1e-12)


def test_a_plain_table_stays_a_plain_table():
    plain = Path(__file__).parent / "data" / "polars" / "naca0012.csv"
    assert sniff_polar(plain) is None
    sp = load_species_file(plain)
    assert sp.recipe.kind == "table" and "polar" not in sp.as_dict() and not sp.metadata


def test_the_fit_interpolates_across_a_gap_and_the_species_says_so():
    sp = load_species_file(XFOIL)
    m = sp.coefficients()
    assert np.isfinite(m.cl(np.deg2rad(11.0)))  # the spline bridges it ...
    c = sp.curves()
    assert c["gaps"] == [{"lo_deg": 10.0, "hi_deg": 12.0, "missing": 3, "model_deg": [10.0, 12.0]}]
    assert any("between 10 and 12 deg (3 angles missing)" in n and "interpolates" in n for n in c["notes"])


def test_toml_chooses_a_member_of_a_folder_by_reynolds_number(tmp_path):
    dst = tmp_path / "sd7003"
    shutil.copytree(FAMILY, dst)
    f = tmp_path / "sp.toml"
    f.write_text('[data]\npolar = "sd7003"\nreynolds = 1e5\n')
    sp = load_species_file(f)
    assert sp.recipe.files == ("sd7003/SD7003_T1_Re0.100_M0.00_N9.0.txt",) and sp.kind == "airfoil"
    assert sp.as_dict()["polar"]["reynolds"] == 1e5
    direct = load_species_file(dst / "SD7003_T1_Re0.100_M0.00_N9.0.txt").coefficients()
    a = np.deg2rad(np.linspace(-4, 12, 33))
    np.testing.assert_array_equal(sp.coefficients().cl(a), direct.cl(a))
    f.write_text('[data]\npolar = "sd7003"\nreynolds = 3e5\n')
    with pytest.raises(DataFileError, match="no polar at Re = 300000; its Reynolds numbers are 60000, 100000, 200000"):
        load_species_file(f)
    f.write_text('[data]\npolar = "sd7003"\n')
    with pytest.raises(DataFileError, match="reynolds = RE"):
        load_species_file(f)
    f.write_text('[data]\ntable = "x.csv"\nreynolds = 1e5\n')
    with pytest.raises(DataFileError, match="goes with 'polar"):
        load_species_file(f)
    with pytest.raises(DataFileError, match="a Reynolds family: Re 60000, 100000, 200000"):
        load_species_file(dst)


def test_find_gaps_against_a_planted_grid():
    grid = np.round(np.arange(-3, 9.01, 0.25), 6)
    drop = {1.0, 4.0, 4.25, 4.5, 4.75}
    a = np.array([x for x in grid if x not in drop])
    step, gaps = find_gaps(a)
    assert step == 0.25
    assert [(g.lo_deg, g.hi_deg, g.missing) for g in gaps] == [(0.75, 1.25, 1), (3.75, 5.0, 4)]
    assert find_gaps(grid)[1] == ()


# --- bad files: one line, naming the file and the line, never echoing content ------------------------------
def _damage(lines):
    out = {}
    out["truncated in the header"] = (lines[:6], "ends at line 6 before")
    out["header and no rows"] = (lines[:12], "no data rows after the column names (line 11)")
    cut = list(lines)
    cut[-1] = cut[-1][:37]  # alpha, CL, CD, CDp of F8.3, F9.4, F10.5, F10.5
    out["truncated last row"] = (cut, f"line {len(lines)}: 4 numbers where the rows above have 7")
    star = list(lines)
    star[14] = star[14][:17] + "*" * 10 + star[14][27:]  # Fortran's F10.5 overflowed: no space before it
    out["overflowed field"] = (star, "line 15, column 'cd': asterisks")
    word = list(lines)
    word[20] = word[20][:8] + "  SECRET" + word[20][17:]
    out["a word in a row"] = (word, "line 21, column 'cl': not a number")
    cond = list(lines)
    cond[8] = " Mach =   0.000     Re =  SECRET     Ncrit =   9.000"
    out["damaged conditions"] = (cond, "line 9: the conditions line")
    twice = list(lines) + [lines[15].replace(lines[15][8:17], "   0.9999")]
    out["two runs at one angle"] = (twice, f"lines 16 and {len(lines) + 1}: two different results")
    neg = list(lines)
    neg[13] = neg[13][:17] + "  -0.00100" + neg[13][27:]
    out["negative drag"] = (neg, "line 14: the drag coefficient is not positive")
    huge = list(lines)  # 10 ** 999 overflowed float() with a traceback (review of issue 33)
    huge[8] = " Mach =   0.000     Re =     0.200 e 999     Ncrit =   9.000"
    out["an exponent of 999"] = (huge, "line 9: the Reynolds number's exponent has more than 2 digits")
    return out


CASES = tuple(_damage(XFOIL.read_text().splitlines()))


@pytest.mark.parametrize("case", CASES)
def test_bad_or_truncated_polars_get_one_line_naming_file_and_line(tmp_path, case):
    lines, expected = _damage(XFOIL.read_text().splitlines())[case]
    f = tmp_path / "bad.pol"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFileError) as err:
        load_species_file(f)
    msg = str(err.value)
    assert expected in msg and "bad.pol" in msg and "\n" not in msg and "SECRET" not in msg


def test_bad_xflr5_row_and_not_a_polar(tmp_path):
    lines = XFLR5.read_text().splitlines()
    lines[15] = " ".join(lines[15].split()[:9])
    f = tmp_path / "bad.txt"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFileError, match="bad.txt: line 16: 9 numbers where the rows above have 12"):
        read_polar(f)
    lines = XFLR5.read_text().splitlines()
    lines[11] = " ".join(lines[11].split()[:8])
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFileError, match="line 12: 8 numbers where the header names 10 columns"):
        read_polar(f)
    with pytest.raises(DataFileError, match="not a solver polar"):
        read_polar(FAMILY / "sd7003.dat")


# --- the command line ----------------------------------------------------------------------------------------
def _pitch_for_alpha(model, alpha_deg):
    a = np.deg2rad(alpha_deg)
    cl, cd = model.clcd(a)
    return float(np.rad2deg(a - np.arctan2(cd, cl)))  # theta = alpha - gamma, cot gamma = CL / CD (eq 2.9)


def test_cli_equilibria_of_an_xfoil_polar_states_conditions_and_flags_a_glide_in_the_gap(cli, tmp_path):
    f = tmp_path / "naca0012.pol"
    shutil.copy(XFOIL, f)
    pitch = _pitch_for_alpha(load_species_file(f).coefficients(), 11.0)
    r = cli("equilibria", f, "--pitch", f"{pitch:.12f}")
    assert r.returncode == 0, r.stderr
    assert "XFOIL 6.99 polar of NACA 0012, Re 200000, Mach 0, Ncrit 9; data kind computed" in r.stdout
    assert "no converged point between 10 and 12 deg (3 angles missing)" in r.stdout
    assert "[in a solver gap: 10.00-12.00 deg]" in r.stdout
    eqs = json.loads(cli("equilibria", f, "--pitch", f"{pitch:.12f}", "--json").stdout)
    inside = [e for e in eqs if abs(e["alpha_deg"] - 11.0) < 1e-6]
    assert len(inside) == 1 and inside[0]["solver_gap_deg"] == [10.0, 12.0]
    assert all(e["solver_gap_deg"] is None for e in eqs if not 10 < e["alpha_deg"] < 12)


def test_cli_coefficients_json_carries_the_header(cli):
    d = json.loads(cli("coefficients", XFLR5, "--json").stdout)
    assert d["polar"]["tool"] == "XFLR5" and d["polar"]["reynolds"] == 1e5 and d["polar"]["ncrit"] == 9.0
    assert d["metadata"] == {"data_kind": "computed"} and d["curves"]["analysed"] == "section polar"
    assert d["polar"]["gaps"] == [{"lo_deg": 6.0, "hi_deg": 7.0, "missing": 1}]


def test_cli_bifurcation_marks_a_fold_that_lies_in_a_solver_gap(cli, tmp_path):
    """The section's max-pitch fold (alpha near 12.8 deg) and its Hopf point (near 12.4 deg): with 12.5 and 13 deg
    left out (not converged) they lie in the gap 12-13.5 deg, and the diagram says so; the min-pitch fold (alpha
    near 14.9 deg) is outside and unmarked."""
    lines = [ln for ln in XFOIL.read_text().splitlines() if not ln.startswith(("  12.500", "  13.000"))]
    f = tmp_path / "gappy.pol"
    f.write_text("\n".join(lines) + "\n")
    d = json.loads(cli("bifurcation", f, "--json").stdout)
    rows = d["folds"] + d["hopf"]
    inside = [r for r in rows if 12.0 < r["pitch_deg"] + r["gamma_deg"] < 13.5]
    assert [r.get("kind", "hopf") for r in inside] == ["max pitch", "hopf"]
    assert all(r["solver_gap_deg"] == [12.0, 13.5] for r in inside)
    assert [r["solver_gap_deg"] for r in d["folds"] if r["kind"] == "min pitch"] == [None]
    text = cli("bifurcation", f).stdout
    assert "in a solver gap: 12.00-13.50 deg]" in text and "no converged point between 12 and 13.5 deg" in text
    # the gap is stated once: by the polar reader's note, not again as a gap the evidence found
    assert "gap of the computed polar" not in text and text.count("between 12 and 13.5 deg") == 1


# --- untrusted polars -----------------------------------------------------------------------------------------
def test_a_hostile_airfoil_name_is_cleaned_and_bounded(tmp_path):
    lines = XFOIL.read_text().splitlines()
    lines[3] = " Calculated polar for: <b>x</b>\x1b[31m" + "A" * 500 + "\x07"
    f = tmp_path / "h.pol"
    f.write_text("\n".join(lines) + "\n")
    name = read_polar(f).airfoil
    assert name.startswith("<b>x</b>[31mAAA") and len(name) == 120 and all(c.isprintable() for c in name)


def test_non_text_a_folder_of_too_many_files_and_a_fifo_are_refused(tmp_path):
    import os

    from glidecore.io import polars

    f = tmp_path / "bin.pol"
    f.write_bytes(XFOIL.read_bytes()[:200] + b"\x00\x01" * 50)
    with pytest.raises(DataFileError, match="not a solver polar"):
        read_polar(f)
    many = tmp_path / "many"
    many.mkdir()
    for i in range(polars.MAX_FAMILY_FILES + 1):
        (many / f"p{i}.txt").write_text("x\n")
    with pytest.raises(DataFileError, match=f"more than the {polars.MAX_FAMILY_FILES}"):
        read_polar_family(many)
    fifo = tmp_path / "fifo.pol"
    os.mkfifo(fifo)
    with pytest.raises(DataFileError, match="not a regular file"):
        read_polar(fifo)
