"""The report page of a Reynolds family (issue 33): what it shows, computed as plain data.

A family (a folder of solver polars of one airfoil at several Reynolds numbers, a solver CSV with several
Re, or a species ``.toml`` naming one) with the animal's size has curves CL(alpha, Re), CD(alpha, Re)
taken at Re = Re* v (:mod:`glidecore.analysis.reynolds`). Its page shows

* the family's members (file, tool, Re, Mach, Ncrit) and the size (epsilon, V*, T*, Re*);
* its curves at the Reynolds numbers of its stable glides, one per stable equilibrium at the page's
  pitches, labelled with that Re and the pitch, with the members' curves faintly behind them;
* every equilibrium at those pitches, with its ``reynolds`` (= Re* v), speed in m/s and the eigenvalues of
  the generalised Jacobian (the speed partials through Re);
* the pitch bifurcation diagram of the Re-dependent model, folds and Hopf points (with their first Lyapunov
  coefficients and types)
  (:func:`glidecore.analysis.reynolds_bifurcation.reynolds_bifurcation`).

The sections of a species' page that glide does not compute for a family yet (velocity polar diagrams and
the pitch slider, periodic orbits, the linear analysis, FMUs, the uncertainty) are listed in
:data:`ABSENT`, one sentence each: they are never computed with a fixed-Re model in its place.
Angles in degrees, speeds rescaled unless a key ends in ``_m_s``.
"""

from __future__ import annotations

import math

import numpy as np

#: the sections of a species' page not made for a Reynolds family yet: (section, the page's sentence)
ABSENT = (
    ("Velocity polar diagrams and the pitch slider",
     "Not drawn for a Reynolds family yet: they need trajectories of the Re-dependent model, which glide does not "
     "integrate yet, and a fixed-Re diagram in their place would be another glider's."),
    ("Periodic orbits",
     "Not computed for a Reynolds family on this page yet: its Hopf points, if any, are in the table above with their "
     "first Lyapunov coefficients and types (sub- or supercritical), but their orbits are not drawn."),
    ("Basins of attraction at take-off",
     "Not computed for a Reynolds family yet (they need the same trajectories as the velocity polar diagrams)."),
    ("Linear analysis (python-control) and transfer functions",
     "Not on this page for a family yet; the eigenvalues in the equilibria table are those of the generalised "
     "Jacobian, with the speed partials through Re (docs: Reynolds-number-dependent gliders)."),
    ("FMUs and scenarios",
     "Not built for a Reynolds family yet: glide's FMUs carry one pair of fixed curves, not CL(alpha, Re) and "
     "CD(alpha, Re)."),
    ("Uncertainty and evidence",
     "Not computed for a family yet: the refits of each member are not propagated to the equilibria and "
     "bifurcations of the family."),
)

#: how many pitches the page's equilibria table has (inside the range of pitches of the stable glides)
N_PITCHES = 5


def page_pitches(diagram) -> list[float]:
    """The page's pitches (deg): :data:`N_PITCHES` evenly inside the pitch range of the branch's stable
    equilibria (within +-90 deg), their ends left out, rounded to 0.1 deg, and pitch 0 if it is in that range;
    the whole branch's range if nothing on it is stable. Empty if the branch is empty."""
    b = diagram.branch
    p = np.asarray(b["pitch_deg"], float)
    stable = np.array([t.startswith("stable") for t in b["type"]], bool) & (np.abs(p) <= 90.0)
    pick = p[stable] if stable.any() else p[np.abs(p) <= 90.0]
    if not pick.size:
        return []
    lo, hi = float(pick.min()), float(pick.max())
    out = {round(float(x), 1) for x in np.linspace(lo, hi, N_PITCHES + 2)[1:-1]}
    if lo <= 0.0 <= hi:
        out.add(0.0)
    return sorted(out)


def _member(m) -> dict:
    return {"file": m.path.name, "tool": m.tool, "version": m.version, "airfoil": m.airfoil,
            "reynolds": m.reynolds, "mach": m.mach, "ncrit": m.ncrit, "n_points": int(m.alpha_deg.size),
            "gaps": [g.text() for g in m.gaps]}


def _eq_row(e, scales, pitch_deg) -> dict:
    d = e.as_dict()
    d["pitch_deg"] = pitch_deg
    g = math.radians(e.gamma_deg)
    d["v_m_s"] = e.v * scales.velocity
    d["vx_m_s"], d["vz_m_s"] = d["v_m_s"] * math.cos(g), -d["v_m_s"] * math.sin(g)
    d["eigenvalues_per_s"] = [[re / scales.time, im / scales.time] for re, im in d["eigenvalues"]]
    return d


def glide_label(e: dict) -> str:
    """The legend's text of the curves at a stable glide's Reynolds number."""
    return f"Re {e['reynolds']:.4g} (pitch {e['pitch_deg']:g} deg, {e['type']})"


def family_page(fam: dict, scales, rho: float, size_label: str, page_id: str) -> dict:
    """Everything the page of a Reynolds family shows (see the module docstring).

    Parameters
    ----------
    fam : dict
        :func:`glidecore.species.files.family_file` of the family ("source", "name", "file").
    scales : glidecore.scaling.Scales
        The animal's scales (eq 2.4-2.6): epsilon, chord, V*, T*.
    rho : float
        Air density, kg/m^3 (Re* = rho c V* / mu).
    size_label : str
        How the size was given (its text on the page).
    page_id : str
        The page's file name without ``.html`` (a safe identifier; it names the figures).
    """
    from ..analysis.reynolds import MU_AIR, family_of, reynolds_equilibria, reynolds_scale
    from ..analysis.reynolds_bifurcation import reynolds_bifurcation
    from ..analysis.reynolds_hopf import type_text
    from ..io.polars import read_polar_family
    from .reynolds_figure import family_curves_figure, sizes_figure
    from .species_figures import embed

    members = read_polar_family(fam["source"])
    family = family_of(fam["source"], name=fam["name"])
    re_star = reynolds_scale(scales.chord, scales.velocity, rho)
    diagram = reynolds_bifurcation(family, re_star)
    pitches = page_pitches(diagram)
    eqs = [_eq_row(e, scales, p) for p in pitches for e in reynolds_equilibria(family, math.radians(p), re_star)]
    glides = [dict(e, label=glide_label(e)) for e in eqs if e["type"].startswith("stable")]
    b = diagram.branch
    stable_pitch = [p for p, t in zip(b["pitch_deg"], b["type"]) if t.startswith("stable") and abs(p) <= 90.0]
    stable_re = [r for r, p, t in zip(b["reynolds"], b["pitch_deg"], b["type"])
                 if t.startswith("stable") and abs(p) <= 90.0]
    from .reynolds_figure import MAX_GLIDE_CURVES

    return {
        "id": page_id, "name": family.name, "file": fam["file"].name,
        "members": [_member(m) for m in members],
        "alpha_range_deg": [math.degrees(family.alpha_min), math.degrees(family.alpha_max)],
        "size": {"label": size_label, "epsilon": scales.epsilon, "chord_m": scales.chord, "rho": rho, "mu": MU_AIR,
                 "velocity_scale_m_s": scales.velocity, "time_scale_s": scales.time, "re_star": re_star},
        "curves": {"figure": embed(family_curves_figure(family, glides), f"{page_id}-curves"),
                   "glides": [{k: g[k] for k in ("reynolds", "pitch_deg", "alpha_deg", "gamma_deg", "type", "label")}
                              for g in glides],
                   "drawn": min(len(glides), MAX_GLIDE_CURVES)},
        "pitches_deg": pitches, "equilibria": eqs,
        "stable": {"pitch_deg": [min(stable_pitch), max(stable_pitch)] if stable_pitch else None,
                   "reynolds": [min(stable_re), max(stable_re)] if stable_re else None},
        "bifurcation": {"figure": embed(sizes_figure([diagram], [size_label]), f"{page_id}-bifurcation"),  # the
                        # section's heading is its title
                        "folds": [f.as_dict() for f in diagram.folds],
                        "hopf": [dict(h.as_dict(), type_text=type_text(h)) for h in diagram.hopf],
                        "summary": diagram.summary(), "not_unique_deg": diagram.not_unique_deg,
                        "segments": _segments(diagram)},
        "absent": [{"section": s, "text": t} for s, t in ABSENT],
    }


def _segments(diagram) -> list[dict]:
    b = diagram.branch
    out = []
    for k in sorted(set(b["segment"])):
        idx = [i for i, s in enumerate(b["segment"]) if s == k]
        out.append({"alpha_deg": [b["alpha_deg"][idx[0]], b["alpha_deg"][idx[-1]]],
                    "reynolds": [b["reynolds"][idx[0]], b["reynolds"][idx[-1]]]})
    return out
