"""The species reports: page data against the analysis, the cache, failures, sizes (no browser here)."""

import csv
import gzip
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from conftest import REPORT_SPECIES, model

#: whole reports or figure sets: `make check` skips them, `make test` runs them
pytestmark = pytest.mark.slow


def page_data(out: Path, sid: str) -> dict:
    from glidecore.report.build import report_cache

    found = list(report_cache().glob(f"{sid}-*/page.json"))
    assert len(found) == 1, found
    return json.loads(found[0].read_text())


def test_every_page_and_its_sections_are_written(built_reports):
    for sid in REPORT_SPECIES:
        html = (built_reports / f"{sid}.html").read_text()
        for k in range(1, 11):
            assert f'href="#' in html and f">{k}. " in html, (sid, k)
        for anchor in ("summary", "coefficients", "bifurcation", "slider", "vpds", "orbits", "linear", "fmu",
                       "units", "provenance"):
            assert f'id="{anchor}"' in html, (sid, anchor)
        assert (built_reports / f"{sid}.html").stat().st_size < 5e6  # README: pages stay under 5 MB
    index = (built_reports / "index.html").read_text()
    for sid in REPORT_SPECIES:
        assert f'href="{sid}.html"' in index
    assert "single filmed trials" in index  # the trial sits under the kinematic squirrel's card
    assert 'id="card-squirrel_trial_54"' not in index


def test_sections_that_do_not_apply_say_so_in_one_line(built_reports):
    html = (built_reports / "constant.html").read_text()
    assert "No Hopf points on the branch" in html
    chukar = (built_reports / "chukar.html").read_text()
    assert "has no physical sizes" in chukar  # section 9: what to supply instead
    trial = (built_reports / "squirrel_trial_54.html").read_text()
    assert "glide orbits squirrel_trial_54" in trial
    assert "No uncertainty analysis" in html and "No uncertainty analysis" in trial


def test_slider_frames_hold_the_equilibria_of_glide_equilibria(built_reports):
    from glidecore.analysis.equilibria import equilibria

    for sid in ("sugar_glider", "squirrel"):
        sl = page_data(built_reports, sid)["slider"]
        p = np.array(sl["pitches_deg"])
        assert np.all(np.diff(p) > 0) and np.max(np.diff(p)) <= 0.5 + 1e-9
        for fr in sl["frames"][::7]:
            want = [e.as_dict() for e in equilibria(model(sid), math.radians(fr["pitch_deg"]))]
            assert fr["equilibria"] == want
            b = fr["basins"]
            total = sum(a["fraction"] for a in b["attractors"]) + b["fell"] + b["undecided"] + b["outside_at_launch"]
            assert total == pytest.approx(1.0, abs=1e-12)


def test_slider_is_finer_near_folds_and_hopf_points():
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.report.slider import slider_pitches

    d = critical_points(model("sugar_glider"))
    p = slider_pitches(d, (0.0, 10.0))
    for x in [f.pitch for f in d.folds] + [h.pitch for h in d.hopf]:
        near = p[np.abs(p - math.degrees(x)) <= 0.6]
        assert near.size >= 10 and np.max(np.diff(near)) <= 0.1 + 1e-9


def test_slider_basins_equal_glide_basins(cli):
    """basins_at_pitches batches all pitches; each pitch is bit-identical to ``glide basins`` there."""
    from glidecore.analysis.basins import basins_at_pitches, launch_grid
    from glidecore.report.slider import BASIN_VX, BASIN_VZ

    vx, vz = launch_grid(BASIN_VX, BASIN_VZ)
    pitches = [-3.0, 0.0, 1.5]
    got = basins_at_pitches(model("squirrel"), np.deg2rad(pitches), vx, vz)
    for p, b in zip(pitches, got):
        r = cli("basins", "squirrel", "--pitch", p, "--vx", *BASIN_VX, "--vz", *BASIN_VZ, "--json")
        assert r.returncode == 0, r.stderr
        want = json.loads(r.stdout)
        assert [x["outcome"] for x in want["launches"]] == b.outcome.tolist()
        assert want["fell_fraction"] == b.fractions()["fell"]


def test_transfer_function_against_eq_2_10_and_the_pitch_sensitivity(built_reports):
    for sid in ("sugar_glider", "squirrel", "kinematic_squirrel"):
        lin = page_data(built_reports, sid)["linear"]
        assert lin["check"]["n_equilibria"] > 100
        assert lin["check"]["max_pole_rel_error"] < 1e-7 and lin["check"]["max_gain_rel_error"] < 1e-7
        tf = lin["tf"]
        poles = sorted((complex(*z) for z in tf["poles"]), key=lambda z: (z.real, z.imag))
        eig = sorted((complex(*z) for z in tf["eigenvalues"]), key=lambda z: (z.real, z.imag))
        for a, b in zip(poles, eig):
            assert abs(a - b) <= 1e-8 * abs(b)
        assert tf["dc_gain"] == pytest.approx(tf["pitch_sensitivity"], rel=1e-8)
        # G(0) from the printed polynomial coefficients is the same static gain
        assert tf["num"][-1] / tf["den"][-1] == pytest.approx(tf["dc_gain"], rel=1e-8)


def test_fmus_beside_the_report_validate_and_scenarios_pass(built_reports):
    from fmpy.validation import validate_fmu

    for sid in ("sugar_glider", "kinematic_squirrel"):
        data = page_data(built_reports, sid)
        for f in data["fmu"]["fmus"]:
            path = built_reports / sid / f["file"]
            assert path.is_file() and validate_fmu(str(path)) == []
            assert {"pitch", "gamma"} <= {v["name"] for v in f["variables"]}
        assert data["fmu"]["scenarios"] and all(r["passed"] for r in data["fmu"]["scenarios"])
        for r in data["fmu"]["scenarios"]:
            for c in r["csv"]:  # gzipped (issue 34: pages that weigh what they show), and a scenario's table
                assert c.endswith(".csv.gz") and (built_reports / sid / c).is_file()
                with gzip.open(built_reports / sid / c, "rt", encoding="utf-8") as fh:
                    rows = list(csv.reader(fh))
                assert rows[0][:3] == ["t", "x", "z"] and len(rows) > 10
                assert all(len(row) == len(rows[0]) and all(math.isfinite(float(v)) for v in row) for row in rows[1:])
        # the scenario plots are in the page; no copy of them stays beside it
        assert not list((built_reports / sid / "scenarios").glob("*.png"))


def test_orbits_section_beside_hopf_theory(built_reports):
    o = page_data(built_reports, "kinematic_squirrel")["orbits"]
    assert o["branches"] and o["figure"]
    continued = [b for b in o["branches"] if b["n"]]
    assert len(continued) >= 2  # the kinematic squirrel's branches from -0.755 and 5.621 deg
    for b in continued:
        # the computed period starts at the Hopf prediction 2 pi / omega (within the first step's change)
        assert min(abs(t - b["predicted_period"]) for t in b["period"]) < 0.05 * b["predicted_period"]


def test_units_convert_with_the_species_scales(built_reports):
    from glidecore.species import get_species

    u = page_data(built_reports, "sugar_glider")["units"]
    sc = get_species("sugar_glider").physical_defaults().scales()
    for r in u["speeds"]:
        assert r["physical"] == pytest.approx(r["rescaled"] * sc.velocity, rel=1e-12)
    for r in u["times"]:
        assert r["physical"] == pytest.approx(r["rescaled"] * sc.time, rel=1e-12)


def test_provenance_names_files_with_their_sha256(built_reports):
    import hashlib

    from glidecore.species import get_species

    sp = get_species("squirrel")
    pv = page_data(built_reports, "squirrel")["provenance"]
    for f, path in zip(pv["files"], sp.data_files()):
        assert f["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert not Path(f["name"]).is_absolute()
    assert "glide report squirrel" in pv["commands"]


def test_second_build_renders_from_the_cache(built_reports, tmp_path, monkeypatch):
    """A build right after another renders every page from the cache and writes the same page. (Both builds
    are this test's: another test may recompute a species' cache entry, with its own date and timings, after
    built_reports was made; issue 37, found by a shuffled single-process run, seed 101. built_reports is
    still asked for: its build fills the cache, so that the first build here is a render too.)"""
    from glidecore.report import build as build_mod

    species = ["constant", "squirrel_trial_54"]
    build_mod.build_reports(tmp_path / "first", species=species, jobs=1, progress=False)  # cached, or computed

    def fail(*a, **k):
        raise AssertionError("recomputed a cached page")

    monkeypatch.setattr(build_mod, "_compute", fail)
    out = tmp_path / "again"
    build_mod.build_reports(out, species=species, jobs=1, progress=False)
    for sid in species:
        assert (out / f"{sid}.html").read_text() == (tmp_path / "first" / f"{sid}.html").read_text()
    assert (out / "constant" / "constant_fmi2.fmu").is_file()  # linked files come from the cache too


def test_a_failing_species_is_listed_and_the_others_written(cli, tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("alpha_deg,cl,cd\n0,0.1,0.2\n10,nan,0.3\n")
    out = tmp_path / "out"
    r = cli("report", "--out", out, "--species", "constant", bad, "--jobs", "1")
    assert r.returncode == 2  # glide's status for an error it explains
    assert "failed" in r.stderr and "broken" in r.stderr
    index = (out / "index.html").read_text()
    assert "failed:" in index and 'href="constant.html"' in index
    assert (out / "constant.html").is_file() and not (out / "broken.html").exists()


def test_the_progress_bar_is_shown_before_the_species_load(monkeypatch, tmp_path, capsys):
    """Issue 34: the first progress line within seconds, not after every species is loaded and its cache key
    computed (10-80 s cold). The species loader here stops the run at the first species: the bar must be on
    stderr by then."""
    import glidecore.species as species_mod
    from glidecore.report import build as build_mod

    seen = {}

    def stop(spec):
        seen["stderr"] = capsys.readouterr().err
        raise KeyboardInterrupt

    monkeypatch.setattr(species_mod, "get_species", stop)
    with pytest.raises(KeyboardInterrupt):
        build_mod.build_reports(tmp_path / "out", species=["snake", "squirrel"], jobs=1, progress=True)
    assert "reports: loading species" in seen["stderr"] and "0/2" in seen["stderr"]


def test_report_jobs_must_be_positive(cli, tmp_path):
    r = cli("report", "--out", tmp_path, "--species", "constant", "--jobs", "0")
    assert r.returncode == 2 and "--jobs" in r.stderr


def test_embed_keeps_svg_small_and_ids_apart():
    from matplotlib.figure import Figure

    from glidecore.report.species_figures import embed

    fig = Figure(figsize=(3, 2))
    fig.subplots().plot([0, 1], [0, 1])
    a, b = embed(fig, "one"), embed(fig, "two")
    assert a["kind"] == "svg" and a["html"].startswith("<svg") and "<text" in a["html"]
    import re

    ids_a, ids_b = set(re.findall(r'id="([^"]+)"', a["html"])), set(re.findall(r'id="([^"]+)"', b["html"]))
    assert ids_a and not ids_a & ids_b
    png = embed(fig, "big", max_svg=10)
    assert png["kind"] == "png" and png["html"].startswith('<img class="fig" src="data:image/png;base64,')


def test_link_writes_an_svg_file_beside_the_page_and_refuses_other_names(tmp_path):
    from matplotlib.figure import Figure

    from glidecore.report.species_figures import link

    fig = Figure(figsize=(3, 2))
    fig.subplots().plot([0, 1], [0, 1])
    d = link(fig, tmp_path / "sp", "sp", "sub/one", 'a "quoted" <figure>')
    assert d["file"] == "sp/sub/one.svg" and (tmp_path / "sp/sub/one.svg").read_bytes().startswith(b"<?xml")
    assert d["bytes"] == (tmp_path / "sp/sub/one.svg").stat().st_size
    assert 'src="sp/sub/one.svg"' in d["html"] and 'alt="a &quot;quoted&quot; &lt;figure&gt;"' in d["html"]
    for bad in ("../x", "/abs", "a/../../b", "a b", ""):
        with pytest.raises(ValueError):
            link(fig, tmp_path / "sp", "sp", bad, "x")
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == ["one.svg"]


def test_every_image_file_a_page_shows_is_beside_it(built_reports):
    import re

    n = 0
    for page in built_reports.glob("*.html"):
        for src in re.findall(r'<img[^>]* src="([^"]+)"', page.read_text()):
            if not src.startswith("data:"):
                target = (built_reports / src).resolve()
                assert built_reports.resolve() in target.parents and target.stat().st_size > 0, (page.name, src)
                n += 1
    if "kinematic_squirrel" in REPORT_SPECIES:
        assert n >= 45  # the pitch histories: 3 figures for each of the 15 trials


def test_no_id_appears_twice_on_a_page(built_reports):
    import re
    from collections import Counter

    for sid in REPORT_SPECIES + ("index",):
        html = (built_reports / f"{sid}.html").read_text()
        body = html.split('<script type="application/json"')[0]  # (the slider's frames are data, not markup)
        dup = [k for k, n in Counter(re.findall(r'\bid="([^"]+)"', body)).items() if n > 1]
        assert dup == [], (sid, dup[:5])


def test_uncertainty_on_the_pages(built_reports):
    """Kinematic squirrel: the bootstrap's feature table; wind-tunnel species: bands on the coefficient figure
    and interval bars on the bifurcation diagram (SVG keeps the legend's words as text)."""
    from glidecore.analysis.uncertainty import bootstrap_kinematic

    u = page_data(built_reports, "kinematic_squirrel")["uncertainty"]
    want = bootstrap_kinematic(200, seed=0).feature_table()  # the page's own numbers, recomputed
    assert [round(f["frequency"], 12) for f in u["features"]] == [round(f["frequency"], 12) for f in want]
    html = (built_reports / "kinematic_squirrel.html").read_text()
    assert 'id="feature-frequencies"' in html and "times the per-bin s.e.m." in html
    sq = (built_reports / "squirrel.html").read_text()
    assert "5-95 % band" in sq and "5-95 % interval of the pitch" in sq and "refits with Gaussian" in sq


def test_the_kinematic_squirrels_page_holds_every_trials_pitch_history(built_reports):
    """Issue 23: the page's pitch-history section has a row for each of the 15 filmed trials with its mean pitch,
    control effort and fit errors, and the numbers are glide's: trial 54's row equals pitch_history(54) run here
    (serially, against the report's parallel workers), and the mean pitch is the mean of the rows."""
    if "kinematic_squirrel" not in REPORT_SPECIES:
        pytest.skip("the kinematic squirrel's page is not among the test reports")
    from glidecore.analysis.pitch_history import pitch_history, selected_trials

    s = page_data(built_reports, "kinematic_squirrel")["pitch_histories"]
    assert "na" not in s, s.get("na")
    rows = s["rows"]
    assert sorted(r["trial"] for r in rows) == sorted(selected_trials()) and len(rows) == 15
    for r in rows:
        assert -90 < r["min_pitch_deg"] <= r["mean_pitch_deg"] <= r["max_pitch_deg"] < 90, r
        assert r["range_deg"] == pytest.approx(r["max_pitch_deg"] - r["min_pitch_deg"], abs=1e-12)
        assert r["total_variation_deg"] >= r["range_deg"] - 1e-12 and r["outside_window_s"] >= 0.0
        assert 0 < r["rms_v_history_m_s"] and 0 < r["rms_v_pitch_0_m_s"] and 0 < r["rms_v_constant_m_s"]
    assert s["mean_pitch_deg"] == pytest.approx(np.mean([r["mean_pitch_deg"] for r in rows]), abs=1e-12)
    lo, hi = s["mean_pitch_interval_deg"]
    assert lo < s["mean_pitch_deg"] < hi
    mine = pitch_history(54).summary()
    row = next(r for r in rows if r["trial"] == 54)
    for k in ("mean_pitch_deg", "range_deg", "total_variation_deg", "rms_v_history_m_s", "rms_v_pitch_0_m_s",
              "rms_v_constant_m_s", "error_reduction"):
        if mine[k] is None:  # "error removed" n/a: pitch 0 fits within the noise (issue 29)
            assert row[k] is None, k
        else:
            assert row[k] == pytest.approx(mine[k], rel=1e-9, abs=1e-12), k
    # issue 29: each row says whether its fit is reliable, and the page lists the unreliable trials
    assert row["reliable"] == mine["reliable"] and row["fit_check"] == mine["fit_check"]
    assert s["unreliable"] == [r["trial"] for r in rows if not r["reliable"]]
    html = (built_reports / "kinematic_squirrel.html").read_text()
    assert 'id="pitch-histories"' in html and html.count("pitch_histories/trial_") >= 45
    assert 'id="pitch-history-reliability"' in html and html.count('class="fit-check"') == 15
    if s["unreliable"]:
        assert "Fits unreliable" in html


def test_each_page_records_the_time_of_its_sections(built_reports):
    """Issue 21's profile by stage: every page's provenance lists the seconds of its sections, the total is
    their sum, species.json carries them (benchmarks/report_bench.py sums them), and the page shows them.
    species.json and the page come from the same build; the report cache's page.json may have been computed
    again since by another test (a refused cache entry is recomputed), so only its sections are compared."""
    summaries = {s["id"]: s for s in json.loads((built_reports / "species.json").read_text())}
    names = {"fmu": "FMUs and scenarios", "linear": "linearisation check", "vpds": "velocity polar diagrams",
             "fit": "fit and coefficients", "bifurcation": "bifurcation diagram", "units": "physical units"}
    for sid in REPORT_SPECIES:
        sec = summaries[sid]["seconds"]
        assert {"fit", "bifurcation", "slider", "vpds", "fmu", "units"} <= set(sec), sec
        assert all(v >= 0 for v in sec.values())
        assert set(page_data(built_reports, sid)["provenance"]["seconds"]) == set(sec)
        html = (built_reports / f"{sid}.html").read_text()
        row = re.search(r"<th>computing time</th><td>([0-9.]+) s: (.*?)</td>", html)
        assert row, sid
        # the total is the sum of the sections (each rounded to 0.01 s in the record, the total shown to 0.1 s)
        assert float(row.group(1)) == pytest.approx(sum(sec.values()), abs=0.05 + 0.01 * len(sec))
        for k, v in sec.items():
            if v >= 0.05:
                assert f"{names.get(k, k.replace('_', ' '))} {v:.1f} s" in row.group(2), (sid, k, v)


def test_no_caption_runs_two_sentences_together_and_each_vpd_caption_fits_its_diagram(built_reports):
    """A caption's sentences are apart ("Valid from -10.00 to 60.00 deg.Shaded: ..." was one word), and a VPD's
    key names saddle manifolds only where the diagram has a saddle."""
    for sid in REPORT_SPECIES:
        html = (built_reports / f"{sid}.html").read_text(encoding="utf-8")
        for cap in re.findall(r"<figcaption>(.*?)</figcaption>", html, re.S):
            text = re.sub(r"<[^>]+>", "", cap)
            assert not re.search(r"[a-z)]\.[A-Z]", text), (sid, text[:300])
        for fig in re.findall(r'<figure id="vpd-\d+">(.*?)</figure>', html, re.S):
            cap = re.search(r"<figcaption>(.*?)</figcaption>", fig, re.S).group(1)
            assert ("saddle manifolds" in cap) == ("saddle at glide angle" in cap), (sid, cap[:300])


def test_the_bifurcation_caption_names_only_the_marks_the_diagram_has(built_reports):
    for sid in REPORT_SPECIES:
        p = page_data(built_reports, sid)
        html = (built_reports / f"{sid}.html").read_text(encoding="utf-8")
        cap = re.search(r'<h2 id="bifurcation">.*?<figcaption>(.*?)</figcaption>', html, re.S).group(1)
        assert ("diamonds: folds" in cap) == bool(p["bifurcation"]["folds"]), sid
        assert ("stars: Hopf points" in cap) == bool(p["bifurcation"]["hopf"]), sid
