"""Everything one species report page shows, computed as plain data (JSON-ready, so it can be cached).

:func:`species_page` runs the whole analysis of one species and returns a
dict with one entry per page section (summary, coefficients, bifurcation,
slider, vpds, orbits, linear, fmu, units, provenance). A section that does
not apply to the species holds ``{"na": "one line saying why"}``. Figures are
already embedded markup (:func:`glidecore.report.species_figures.embed`).
Files the page links (the FMUs, scenario CSVs and plots) are written into
``files_dir``.

Angles in degrees, velocities and times rescaled (eq 2.5-2.8), unless a key says otherwise.

The sections live in modules of their own (:mod:`.species_facts`, :mod:`.dynamics_sections`,
:mod:`.model_sections`, :mod:`.uncertainty_sections`); this module assembles them, with the summary, the
slider and the index card's thumbnail. Their names are importable from here as well.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import species_figures as sf
from .dynamics_sections import (CRITICAL_DISTANCE_DEG, STABILITY_MARGIN, _edges, _evidence_or_none,  # noqa: F401
                                _with_verdicts, linear_section, orbit_section, representative_equilibrium,
                                stability_margin, trim_polynomial, vpd_section)
from .model_sections import (SCENARIO_TIMEOUT, UNIT_SPEEDS, UNIT_TIMES, epsilon_plot, fmu_section,  # noqa: F401
                             sf_png, units_section)
from .species_facts import DEG, KIND_TEXT, command_name, is_trial, provenance  # noqa: F401
from .uncertainty_sections import REPORT_RESAMPLES, pitch_history_section, uncertainty_section  # noqa: F401


def _rows(points) -> list[dict]:
    return [p.as_dict() for p in points]


def headline(sp, model, diag) -> dict:
    """The summary's numbers: stable glide angles and their pitches, folds, Hopf points, reachability."""
    from ..analysis.basins import basins

    b = diag.branch
    # (the branch continues past pitch -90 deg into backward dives; a pitch is within +-90 deg)
    stable = np.char.startswith(b.type.astype(str), "stable") & (np.abs(b.theta) <= math.pi / 2)
    out = {"folds_deg": [f.pitch * DEG for f in diag.folds], "hopf_deg": [h.pitch * DEG for h in diag.hopf]}
    if stable.any():
        out["stable_gamma_deg"] = [float(np.nanmin(b.gamma[stable]) * DEG), float(np.nanmax(b.gamma[stable]) * DEG)]
        out["stable_pitch_deg"] = [float(np.nanmin(b.theta[stable]) * DEG), float(np.nanmax(b.theta[stable]) * DEG)]
    else:
        out["stable_gamma_deg"] = out["stable_pitch_deg"] = None
    th = b.theta * DEG
    if np.nanmin(th) <= 0.0 <= np.nanmax(th):
        bs = basins(model, 0.0)
        fr = bs.fractions()
        reach = sum(fr[f"equilibrium_{k}"] for k in range(len(bs.attractors)))
        out["takeoff"] = {"n_launches": int(bs.outcome.size), "stable_fraction": reach,
                          "attractors": [{"type": e.type, "gamma_deg": e.gamma * DEG,
                                          "fraction": fr[f"equilibrium_{k}"]} for k, e in enumerate(bs.attractors)],
                          "fell": fr["fell"], "outside_at_launch": fr["outside_at_launch"]}
    else:
        out["takeoff"] = None
    return out


def species_page(species, files_dir, data_dir=None, scenario_hosts=None, digitisation=None) -> dict:
    """All sections of the report page of ``species`` (id, Species or species file); linked files go into
    ``files_dir`` (created). ``digitisation``: the digitisation check's error model for species fitted to
    digitised points (:func:`uncertainty_section`). Raises GlideError when a part of the analysis fails."""
    from ..aero.fitquality import fit_quality
    from ..analysis.bifurcation import critical_points
    from ..species import get_species
    import time

    sp = get_species(species)
    files_dir = Path(files_dir)
    files_dir.mkdir(parents=True, exist_ok=True)
    seconds = {}

    def stage(name, fn, *args):
        # each section's own time (s, wall clock, this process): the page's profile in its provenance
        t0 = time.perf_counter()
        out = fn(*args)
        seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - t0
        return out

    model = stage("fit", sp.coefficients, data_dir)
    diag = stage("bifurcation", critical_points, model)
    summary = sp.as_dict(data_dir)
    vpds = sf.vpd_pitches(sp.id, diag)
    pitches = [p for p, _ in vpds]
    with_orbits = bool(diag.hopf) and not is_trial(sp)
    orbits = stage("orbits", orbit_section, sp, model, diag)
    branches = None
    if with_orbits:
        from ..analysis.orbits import orbit_branches

        branches = stage("orbits", orbit_branches, model)
    ev = stage("evidence", _evidence_or_none, sp, diag, data_dir)
    unc = stage("uncertainty", uncertainty_section, sp, data_dir, digitisation, ev)
    bands = unc.get("bands") if unc else None
    feats = None if ev is None else [p.as_dict() for p in ev.points]

    def bifurcation_part():
        return {"figure": sf.embed(sf.bifurcation_figure(sp.id, model, diag, pitches, branches, feats),
                                   f"{sp.id}-bifurcation"),
                "folds": _with_verdicts(_rows(diag.folds), "fold", ev),
                "hopf": _with_verdicts(_rows(diag.hopf), "hopf", ev),
                "edges": _edges(diag, model),
                "evidence": None if ev is None else {k: x for k, x in ev.as_dict().items() if k != "points"},
                "robustness_warnings": [] if ev is None else ev.warnings(),
                **_thumbnail(sp.id, model, diag, pitches)}

    bifurcation = stage("bifurcation", bifurcation_part)
    quality = stage("fit", fit_quality, model)
    page = {"id": sp.id, "name": sp.name, "trial": is_trial(sp), "summary": summary,
            "kind_text": KIND_TEXT.get(sp.kind, sp.kind), "headline": headline(sp, model, diag),
            "uncertainty": unc or {"na": "No uncertainty analysis: " + ("constant coefficients have no data."
                                                                     if sp.kinematics is None else
                                                                     "a single trial cannot be resampled (the "
                                                                     "kinematic squirrel's page has the bootstrap).")},
            "coefficients": {"figure": stage("fit", lambda: sf.embed(sf.coefficient_figure(sp, model, data_dir, bands),
                                                                     f"{sp.id}-coefficients")),
                             "kinematic": sp.kinematics is not None,
                             "jumps": [] if ev is None else [j.as_dict() for j in ev.jumps],
                             "fit": None if quality is None else quality.as_dict()},
            "bifurcation": bifurcation,
            "slider": stage("slider", _slider, model, diag, pitches),
            "vpds": stage("vpds", vpd_section, sp, model, diag, vpds, with_orbits, data_dir),
            "pitch_histories": stage("pitch_histories", pitch_history_section, sp, model, diag, files_dir, data_dir),
            "orbits": orbits, "linear": stage("linear", linear_section, sp, model, diag),
            "fmu": stage("fmu", fmu_section, sp, files_dir, data_dir, scenario_hosts),
            "units": stage("units", units_section, sp, model, data_dir), "provenance": provenance(sp, data_dir)}
    page["provenance"]["seconds"] = {k: round(v, 2) for k, v in seconds.items()}
    page["provenance"]["seconds_total"] = round(sum(seconds.values()), 2)
    return page


def _slider(model, diag, pitches) -> dict:
    from .slider import axes_markup, pitch_frames

    sl = pitch_frames(model, diag, pitches)
    sl["axes"] = axes_markup(sl["box"])
    sl["initial"] = int(np.argmin(np.abs(np.asarray(sl["pitches_deg"]))))  # the frame nearest pitch 0
    return sl


def _thumbnail(sp_id, model, diag, pitches) -> dict:
    """A small PNG of the bifurcation diagram for the index card (data URI)."""
    import base64
    import io

    from matplotlib.figure import Figure

    from .bifurcation_figure import draw_bifurcation, feature_window

    fig = Figure(figsize=(3.2, 2.3))
    ax = fig.subplots()
    w = feature_window(diag, pitches)
    draw_bifurcation(ax, model, diag, (), zoom=(w[0], w[1], 0.0, 90.0))
    ax.set_xlabel("pitch (deg)", fontsize=7)
    ax.set_ylabel("glide angle (deg)", fontsize=7)
    ax.tick_params(labelsize=6)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150)
    return {"thumbnail": "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii"),
            "thumbnail_key": thumbnail_key(ax)}


#: the key's symbol of a matplotlib marker (the thumbnails' folds and Hopf points)
_SYMBOLS = {"D": "\u25c6", "*": "\u2605", "o": "\u25cf", "s": "\u25a0", "^": "\u25b2", "v": "\u25bc"}


def thumbnail_key(ax) -> list[dict]:
    """The key of a thumbnail from what its axes hold: one ``{'label', 'colour', 'kind'}`` per legend entry
    (kind 'line', 'area' or a marker's symbol), then the dashed pitch lines and their arrows if drawn. The
    index shows the key once above the cards, the union of the thumbnails' keys."""
    from matplotlib.colors import to_hex

    handles, labels = ax.get_legend_handles_labels()
    out = []
    for h, label in zip(handles, labels):
        if hasattr(h, "get_marker") and h.get_marker() not in (None, "None", "", " "):
            out.append({"label": label, "colour": to_hex(h.get_color()), "kind": _SYMBOLS.get(h.get_marker(), "\u25cf")})
        elif hasattr(h, "get_facecolor") and not hasattr(h, "get_xydata"):
            fc = h.get_facecolor()
            out.append({"label": label, "colour": to_hex(fc[0] if np.ndim(fc) == 2 else fc), "kind": "area"})
        else:
            out.append({"label": label, "colour": to_hex(h.get_color()), "kind": "line"})
    if any(ln.get_linestyle() == "--" and ln.get_label().startswith("_") for ln in ax.get_lines()):
        out.append({"label": "pitches of the page's velocity polar diagrams", "colour": "#595959", "kind": "dashed"})
    if any(ln.get_marker() in ("^", "v") for ln in ax.get_lines()):
        out.append({"label": "passive direction of the glide angle there", "colour": "#333333",
                    "kind": "\u25b2\u25bc"})
    return out
