"""The sections of a species page that show glide's analysis of the model: the velocity polar diagrams, the
periodic orbits, the python-control check with a transfer function, and the branch's edges and the evidence of
its folds and Hopf points (plain data, figures embedded)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import GlideError
from ..integrate import Stop
from . import species_figures as sf
from .species_facts import DEG, command_name, is_trial


def _reading(d) -> str:
    """One line on a VPD: which equilibria, which separatrix, where the trajectories go."""
    inside = [e for e in d.equilibria if d.contains(e.vx, e.vz)]
    if not inside:
        parts = ["No equilibrium in the box"]
    else:
        parts = ["Equilibria: " + ", ".join(f"{e.type} at glide angle {e.gamma * DEG:.2f} deg, speed {e.v:.3f}"
                                              for e in inside)]
    if d.saddles:
        parts.append("the stable manifold of the saddle" + ("s" if len(d.saddles) > 1 else "")
                     + " (red) is the separatrix between glides that end at different outcomes")
    st = d.paths.status
    n = len(st)
    ends = {Stop.TIME_LIMIT: "are still gliding at t = 30 (most near an equilibrium)", Stop.BOX: "leave the box",
            Stop.DATA_RANGE: "leave the data range (stall or dive beyond the measured angles)"}
    counts = [f"{int(np.sum(st == k))} of {n} trajectories {v}" for k, v in ends.items() if np.sum(st == k)]
    if counts:
        parts.append("; ".join(counts))
    if d.orbits:
        parts.append(", ".join(f"{'stable' if o.stable else 'unstable'} periodic orbit of period {o.period:.2f}"
                               for o, _, _ in d.orbits))
    return "; ".join(parts) + "."


def vpd_section(sp, model, diag, pitches, with_orbits: bool, data_dir=None) -> list[dict]:
    from ..analysis.vpd import velocity_polar_diagram
    from .vpd_figure import vpd_caption

    out = []
    for p, panel in pitches:
        d = velocity_polar_diagram(model, math.radians(p), orbits=with_orbits, trial=True, data_dir=data_dir)
        d.species = sp.name
        if d.trial is None and sp.kinematics is not None and sp.trial is not None:
            from ..analysis.vpd import trial_track

            d.trial = trial_track(sp, data_dir)
        out.append({"pitch_deg": p, "panel": panel, "reading": _reading(d), "caption": vpd_caption(d),
                    "figure": sf.embed(sf.vpd_panel(d), f"{sp.id}-vpd-{p:g}")})
    return out


def orbit_section(sp, model, diag) -> dict:
    if not diag.hopf:
        return {"na": "No Hopf points on the branch, so no periodic orbits are born from it."}
    predictions = [h.as_dict() for h in diag.hopf]
    if is_trial(sp):
        return {"predictions": predictions, "branches": [], "figure": None,
                "note": ("The orbit branches of single trials are not continued in the report (30-70 s each); "
                         f"`glide orbits {command_name(sp)}` computes them. The table gives the Hopf-theory predictions.")}
    from ..analysis.orbits import orbit_branches

    brs = orbit_branches(model)
    rows = []
    for br in brs:
        os_ = br.orbits
        row = {"hopf_pitch_deg": br.hopf.pitch * DEG, "criticality": br.hopf.criticality,
               "predicted_period": br.hopf.period, "n": len(os_), "end": br.end,
               "other_hopf_pitch_deg": br.other_hopf.pitch * DEG if br.other_hopf else None}
        if os_:
            row.update(pitch_deg=[min(o.pitch for o in os_) * DEG, max(o.pitch for o in os_) * DEG],
                       period=[min(o.period for o in os_), max(o.period for o in os_)],
                       gamma_min_deg=min(o.gamma_min for o in os_) * DEG,
                       gamma_max_deg=max(o.gamma_max for o in os_) * DEG,
                       stable=sorted({"stable" if o.stable else "unstable" for o in os_}),
                       max_multiplier=float(max(np.max(np.abs(o.multipliers)) for o in os_)))
        rows.append(row)
    return {"predictions": predictions, "branches": rows, "note": "",
            "figure": sf.embed(sf.orbit_figure(brs), f"{sp.id}-orbits")}


#: the stability margin an equilibrium of the linear analysis needs: -max Re(lambda) / max |lambda|
STABILITY_MARGIN = 0.05

#: ... and its angle of attack this far (deg) from every fold and Hopf point and the ends of the data range
CRITICAL_DISTANCE_DEG = 1.0


def stability_margin(eq) -> float:
    """-max Re(lambda) / max |lambda| of an equilibrium's eigenvalues (eq 2.10): > 0 stable, near 0 on the edge
    of stability (a fold or a Hopf point)."""
    lam = np.asarray(eq.eigenvalues, complex)
    big = float(np.max(np.abs(lam)))
    return -float(np.max(lam.real)) / big if big > 0 else 0.0


def representative_equilibrium(model, diag):
    """A stable equilibrium for the transfer function with a clear stability margin: at pitch 0 the stable one
    with the largest speed among those with margin >= :data:`STABILITY_MARGIN` whose angle of attack lies at
    least :data:`CRITICAL_DISTANCE_DEG` from every fold and Hopf point and from the ends of the data range;
    else the stable branch sample nearest
    pitch 0 that meets both (the sample is an exact equilibrium of its own pitch); else the stable sample
    with the largest margin. None without a stable equilibrium."""
    from ..analysis.equilibria import equilibria, equilibrium_at

    crit = np.array([f.alpha for f in diag.folds] + [h.alpha for h in diag.hopf]
                    + [a for a in model.alpha_range if np.isfinite(a)])

    def clear(e):
        far = not crit.size or np.min(np.abs(crit - e.alpha)) >= math.radians(CRITICAL_DISTANCE_DEG)
        return far and stability_margin(e) >= STABILITY_MARGIN

    st = [e for e in equilibria(model, 0.0) if e.type.startswith("stable") and clear(e)]
    if st:
        return max(st, key=lambda e: e.v)
    b = diag.branch
    m = np.flatnonzero(np.char.startswith(b.type.astype(str), "stable") & (np.abs(b.theta) < math.pi / 2))
    if not m.size:
        return None
    best = None
    for k in m[np.argsort(np.abs(b.theta[m]))]:
        e = equilibrium_at(model, float(b.alpha[k]))
        if clear(e):
            return e
        best = e if best is None or stability_margin(e) > stability_margin(best) else best
    return best


def trim_polynomial(coeffs, rtol: float = 1e-9) -> np.ndarray:
    """A polynomial's coefficients (highest power first) without leading ones below ``rtol`` of the largest:
    rounding in the state-space to transfer-function conversion leaves a leading coefficient of ~1e-17 where
    the true one is zero, whose root would be a spurious zero near -1e17."""
    c = np.atleast_1d(np.asarray(coeffs, float))
    big = np.max(np.abs(c)) if c.size else 0.0
    k = 0
    while k < c.size - 1 and abs(c[k]) <= rtol * big:
        k += 1
    return c[k:]


def linear_section(sp, model, diag) -> dict:
    """python-control's linearisation checked against eq 2.10 and the pitch sensitivity, and the transfer
    function pitch -> glide angle at a stable equilibrium."""
    import control

    from ..analysis.linearize import glide_iosys, linearize_accurate, verify_linearization

    chk = verify_linearization(model).as_dict()
    out = {"check": {k: chk[k] for k in ("n_equilibria", "max_pole_rel_error", "max_gain_rel_error")}}
    eq = representative_equilibrium(model, diag)
    if eq is None:
        out["tf"] = {"na": "No stable equilibrium on the branch: no representative transfer function."}
        return out
    lin = linearize_accurate(glide_iosys(model), [eq.vx, eq.vz], [eq.pitch])
    A, B, C, D = (np.asarray(M, float) for M in (lin.A, lin.B, lin.C, lin.D))
    g = control.ss(A, B, C[:1], D[:1])
    tf = control.ss2tf(g)
    num, den = (np.atleast_1d(np.squeeze(x)) for x in (tf.num[0][0], tf.den[0][0]))
    num = trim_polynomial(num)
    poles, zeros = np.asarray(g.poles()), np.roots(num)
    omega = np.logspace(-2, 2, 300)
    resp = control.frequency_response(g, omega)
    mag, ph = np.squeeze(resp.magnitude), np.degrees(np.unwrap(np.squeeze(resp.phase)))
    title = f"pitch -> glide angle at the {eq.type}, pitch {eq.pitch * DEG:.2f} deg, gamma* {eq.gamma * DEG:.2f} deg"
    if not np.any(mag > 1e-12):  # constant coefficients: pitch does not enter eq 2.5-2.6 at all
        out["tf"] = {"na": "The glide angle does not depend on pitch (the coefficients do not depend on the angle "
                           "of attack): the transfer function from pitch to glide angle is zero."}
        return out
    out["tf"] = {"equilibrium": eq.as_dict(), "margin": stability_margin(eq), "num": (num / den[0]).tolist(), "den": (den / den[0]).tolist(),
                 "poles": [[float(z.real), float(z.imag)] for z in poles],
                 "zeros": [[float(z.real), float(z.imag)] for z in zeros],
                 "eigenvalues": [[float(z.real), float(z.imag)] for z in eq.eigenvalues],
                 "dc_gain": float(np.real(g.dcgain())), "pitch_sensitivity": float(eq.sensitivity),
                 "figure": sf.embed(sf.bode_figure(omega, mag, ph, title), f"{sp.id}-bode")}
    return out


def _with_verdicts(rows, kind, ev) -> list[dict]:
    """Fold or Hopf rows with their evidence (:mod:`glidecore.analysis.evidence`; None for constant
    coefficients)."""
    for r in rows:
        v = None if ev is None else ev.for_feature(kind, r["pitch_deg"])
        r["evidence"] = None if v is None else v.as_dict()
    return rows


def _evidence_or_none(sp, diag, data_dir=None):
    """The evidence for the species' folds and Hopf points, or None (constant coefficients; a failure is
    logged: the page never fails because of it)."""
    import logging

    from ..analysis.evidence import evidence

    if sp.recipe is None and sp.kinematics is None:
        return None
    try:
        return evidence(sp, diag, data_dir=data_dir)
    except GlideError as exc:
        logging.getLogger(__name__).warning("species %s: the evidence failed: %s", sp.id, exc)
        return None


def _edges(diag, model) -> list[dict]:
    """The edges of the branch. An edge at a pitch that ``--pitch`` refuses (outside [-90, 90] deg: the branch
    continues past -90 deg into backward dives) carries the reason (``refused``) and is shown only with it;
    an edge that ``--pitch`` accepts but does not list among its equilibria (the end of the data range or
    CL = 0 lies exactly there) says so (``unlisted``)."""
    from ..analysis.equilibria import equilibria
    from ..checks import pitch_deg

    out = []
    for e in diag.edges:
        r = e.as_dict()
        r["refused"] = r["unlisted"] = None
        try:
            pitch_deg(r["pitch_deg"], "--pitch")
        except GlideError as exc:
            r["refused"] = str(exc)
            out.append(r)
            continue
        try:
            listed = any(abs(q.alpha - e.alpha) < 1e-6 for q in equilibria(model, float(e.pitch)))
        except GlideError:
            listed = False
        if not listed:
            r["unlisted"] = (f"glide equilibria --pitch {r['pitch_deg']:.4g} does not list it: the branch ends "
                             f"there ({e.reason})")
        out.append(r)
    return out
