"""The registry, physical sizes, user species and data-folder resolution."""

import numpy as np
import pytest

from glidecore import get_species, load_species_file, simulate, species_ids
from glidecore.aero.fitting import resolve_smoothing
from glidecore.errors import DataDirectoryError
from glidecore.io.datadir import PACKAGE_DATA_DIR, resolve_data_dir


def test_registry_ids():
    ids = species_ids()
    assert ids[:8] == ["squirrel", "snake", "chukar", "sugar_glider", "dragonfly", "flying_fish", "constant",
                       "kinematic_squirrel"]
    assert ids[8:23] == [f"squirrel_trial_{n:02d}" for n in (8, 15, 17, 19, 22, 23, 27, 29, 33, 34, 45, 46, 50, 54, 59)]
    assert ids[23:] == ["squirrel_010mm", "sugar_glider_4_5ms", "sugar_glider_fur", "chukar_8dph", "chukar_10dph",
                        "chukar_49dph", "chukar_100dph"]
    for sid in species_ids():
        sp = get_species(sid)
        assert sp.name and sp.citation and sp.latin


@pytest.mark.parametrize("sid, eps, chord_m", [
    ("squirrel", 0.0165789, 0.169), ("snake", 0.00439082068965517, 0.022),
    ("sugar_glider", 0.0257876732673267, 0.135), ("flying_fish", 0.00346840867384615, 0.0336230769230769),
    ("dragonfly", 0.103786690821224, 0.0296733212341198),
])
def test_physical_defaults_from_epsilon_table(sid, eps, chord_m):
    p = get_species(sid).physical_defaults()
    assert p.epsilon == eps and p.chord == pytest.approx(chord_m, rel=1e-14)
    assert "epsilon.csv" in p.source


def test_table_epsilon_is_consistent_with_its_sizes():
    # eps = rho c S / (2 m): the table's rows imply rho = 1.18 kg/m^3 (not 1.204); checked on the squirrel row
    p = get_species("squirrel").physical_defaults()
    rho = p.epsilon * 2 * p.mass / (p.chord * p.area)
    assert rho == pytest.approx(1.18, abs=0.005)


def test_chukar_asks_for_sizes():
    s = get_species("chukar").as_dict()
    assert s["physical"] is None and "supply them" in s["physical_missing"]


def test_user_csv_species(tmp_path):
    a = np.arange(-10, 61, 5.0)
    cl = 0.9 * np.sin(np.deg2rad(2 * a + 10))
    cd = 0.1 + 0.8 * np.sin(np.deg2rad(a + 10)) ** 2
    p = tmp_path / "my_glider.csv"
    p.write_text("alpha_deg,cl,cd\n" + "\n".join(f"{x},{y},{z}" for x, y, z in zip(a, cl, cd)) + "\n")
    sp = get_species(str(p))
    m = sp.coefficients()
    np.testing.assert_allclose(m.alpha_range_deg, (-10, 60), atol=1e-12)
    # a user's file: degree 3 and the smoothing chosen from the points (README 'Your own species')
    assert m.lift.degree == 3 and sp.recipe.smoothing == "auto"
    assert m.lift.smoothing == resolve_smoothing("auto", np.deg2rad(a), cl) and m.lift.smoothing < 1e-5
    np.testing.assert_allclose(m.cl(np.deg2rad(a)), cl, atol=1e-3)
    r = simulate(sp, (0.5, 0.0), 0.0, t_max=2.0)
    assert r.t[-1] > 0


def test_user_toml_species(tmp_path):
    a = np.arange(0, 41, 5.0)
    (tmp_path / "l.csv").write_text("\n".join(f"{x}, {0.02 * x}" for x in a) + "\n")
    (tmp_path / "d.csv").write_text("\n".join(f"{x}, {0.1 + 0.0002 * x * x}" for x in a) + "\n")
    t = tmp_path / "glider.toml"
    t.write_text('id = "toy"\nname = "Toy glider"\n[data]\nlift = "l.csv"\ndrag = "d.csv"\n'
                 '[fit]\ndegree = 2\nsmoothing = 0.0\nrange_deg = [5, 35]\n'
                 '[physical]\nchord_cm = 10\nmass_g = 100\narea_cm2 = 200\n')
    sp = load_species_file(t)
    assert sp.id == "toy" and sp.name == "Toy glider"
    m = sp.coefficients()
    np.testing.assert_allclose(m.alpha_range_deg, (5, 35), atol=1e-12)
    np.testing.assert_allclose(m.cl(np.deg2rad(a[1:-1])), 0.02 * a[1:-1], atol=1e-12)  # s = 0: interpolates
    p = sp.physical_defaults()
    assert p.epsilon == pytest.approx(1.204 * 0.1 * 0.02 / (2 * 0.1), rel=1e-14)


def test_data_dir_resolution_order(tmp_path, monkeypatch):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    monkeypatch.setenv("GLIDE_DATA", str(tmp_path / "b"))
    assert resolve_data_dir(tmp_path / "a") == tmp_path / "a"
    assert resolve_data_dir() == tmp_path / "b"
    monkeypatch.delenv("GLIDE_DATA")
    # without either, the data installed with the package, wherever the clone or install is
    assert resolve_data_dir() == PACKAGE_DATA_DIR
    assert (PACKAGE_DATA_DIR / "scaling" / "epsilon.csv").is_file()
    monkeypatch.setenv("GLIDE_DATA", str(tmp_path / "missing"))
    with pytest.raises(DataDirectoryError, match="GLIDE_DATA"):
        resolve_data_dir()


def test_reproduce_commands_name_a_users_file_and_a_built_in_by_its_id(tmp_path):
    """A report page's "how to reproduce" commands run in the species file's folder: a user's species is named
    by its file (quoted for a shell), a built-in by its id; every command names the file, never the species'
    id (which no command accepts for a user's species) nor the folder of the machine it was made on."""
    from glidecore.report.page_data import command_name, provenance

    a = np.arange(0, 41, 5.0)
    folder = tmp_path / "my data"
    folder.mkdir()
    (folder / "l.csv").write_text("\n".join(f"{x}, {0.02 * x}" for x in a) + "\n")
    (folder / "d.csv").write_text("\n".join(f"{x}, {0.1 + 0.0002 * x * x}" for x in a) + "\n")
    t = folder / "my glider.toml"
    t.write_text('id = "toy"\nname = "Toy glider"\n[data]\nlift = "l.csv"\ndrag = "d.csv"\n'
                 '[fit]\ndegree = 2\nsmoothing = 0.0\nrange_deg = [5, 35]\n')
    sp = load_species_file(t)
    assert command_name(sp) == "'my glider.toml'"
    pv = provenance(sp)
    assert pv["user_file"] == "my glider.toml" and str(tmp_path) not in " ".join(pv["commands"])
    assert len(pv["commands"]) >= 5 and all("'my glider.toml'" in c and " toy " not in c + " "
                                            for c in pv["commands"]), pv["commands"]
    assert command_name(get_species("snake")) == "snake"
