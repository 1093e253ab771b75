"""Everything one species report page shows, computed as plain data (JSON-ready, so it can be cached).

:func:`species_page` runs the whole analysis of one species and returns a
dict with one entry per page section (summary, coefficients, bifurcation,
slider, vpds, orbits, linear, fmu, units, provenance). A section that does
not apply to the species holds ``{"na": "one line saying why"}``. Figures are
already embedded markup (:func:`glidecore.report.species_figures.embed`).
Files the page links (the FMUs, scenario CSVs and plots) are written into
``files_dir``.

Angles in degrees, velocities and times rescaled (eq 2.5-2.8), unless a key says otherwise.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import math
import shlex
import shutil
from pathlib import Path

import numpy as np

from .. import __version__
from ..errors import GlideError
from ..integrate import Stop
from . import species_figures as sf

DEG = 180.0 / math.pi
KIND_TEXT = {"airfoil": "airfoil or wing model in a wind tunnel", "whole animal": "whole animal in a wind tunnel",
             "kinematics": "kinematic: coefficients derived from filmed glides (paper SI section 4)",
             "constant": "constant coefficients (paper SI section 3)"}
#: the scaled speeds and times converted to physical units on every page
UNIT_SPEEDS = (0.25, 0.5, 1.0, 1.5)
UNIT_TIMES = (1.0, 10.0, 30.0)


def is_trial(sp) -> bool:
    """A single filmed trial of the kinematic squirrel (grouped under it on the index)."""
    return sp.kinematics is not None and sp.trial is not None


def _rows(points) -> list[dict]:
    return [p.as_dict() for p in points]


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# --- sections -----------------------------------------------------------------------------------------------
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


#: seconds the scenarios of one species on one host may take in their worker process
SCENARIO_TIMEOUT = 900.0


def fmu_section(sp, files_dir: Path, data_dir=None, hosts=None) -> dict:
    """The species' FMUs (FMI 2 and 3) copied into ``files_dir``, their variables, and its scenarios' results
    (run by the scenario library in a worker process: an FMU's Python runtime is never loaded into this
    process)."""
    from fmpy import read_model_description

    from ..fmu.build import cached_fmu
    from ..io.processes import run_isolated
    from ..scenarios.run import run_scenarios_as_dicts
    from ..scenarios.spec import library

    def entry(fmi, dst, extra=()):
        md = read_model_description(str(dst))
        return {"fmi": fmi, "file": dst.name, "bytes": dst.stat().st_size, "version": md.fmiVersion,
                "kinds": [k for k, v in (("co-simulation", md.coSimulation), ("model exchange", md.modelExchange))
                          if v] + list(extra),
                "variables": [{"name": v.name, "causality": v.causality, "unit": v.unit or "",
                               "description": v.description or "", "start": v.start} for v in md.modelVariables]}

    fmus = []
    for fmi in (2, 3):
        dst = files_dir / f"{sp.id}_fmi{fmi}.fmu"
        shutil.copyfile(cached_fmu(sp, fmi, data_dir), dst)
        fmus.append(entry(fmi, dst))
    from ..errors import OutputError
    from ..fmu.native import cached_native_fmu

    native_note = ""
    try:  # the same model as generated C (CS + ME), for hosts without Python; built once per content hash
        for fmi in (2, 3):
            dst = files_dir / f"{sp.id}_native_fmi{fmi}.fmu"
            shutil.copyfile(cached_native_fmu(sp, fmi, data_dir), dst)
            fmus.append(entry(fmi, dst, ["native C, no Python needed"]))
    except OutputError as exc:  # no C compiler here: the page says so
        native_note = f"No native FMU: {exc}"
    scen = [s for s in library().values() if s.species == sp.id]
    results = []
    if scen:
        out = files_dir / "scenarios"
        out.mkdir(exist_ok=True)
        first = {s.name: (hosts or s.hosts)[0] for s in scen}
        runs = {}
        for host in sorted(set(first.values())):
            names = [n for n, h in first.items() if h == host]
            for r in run_isolated(run_scenarios_as_dicts, names, host, str(out), timeout=SCENARIO_TIMEOUT,
                                  what=f"the scenarios of {sp.id} on {host}"):
                runs[r["name"]] = r
        for s in scen:
            r = runs[s.name]
            plots = [sf_png(out / p) for p in r["plot"]]
            results.append({"name": s.name, "description": s.description, "host": r["host"], "fmi": r["fmi"],
                            "passed": r["passed"], "expected": r["expected"], "measured": r["measured"],
                            "tolerance": r["tolerance"], "csv": [f"scenarios/{c}" for c in r["csv"]],
                            "plots": plots})
    return {"fmus": fmus, "scenarios": results, "native_note": native_note}


def sf_png(path: Path) -> str:
    import base64

    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def epsilon_plot(epsilon, name, key, data_dir=None) -> dict:
    """Figure 8 with ``epsilon`` marked, or {'na': why} when the scaling table cannot be read."""
    try:
        return sf.embed(sf.epsilon_figure(epsilon, name, data_dir), key)
    except GlideError as exc:
        return {"na": f"Figure 8 needs the scaling table: {exc}", "html": ""}


def units_section(sp, model, data_dir=None) -> dict:
    try:
        phys = sp.physical_defaults(data_dir)
    except GlideError as exc:
        return {"na": str(exc), "figure": epsilon_plot(None, sp.name, f"{sp.id}-eps", data_dir)}
    sc = phys.scales()
    from ..analysis.equilibria import equilibria

    eqs = equilibria(model, 0.0)
    speeds = [{"what": f"{v:g}", "rescaled": v, "physical": float(sc.to_physical("velocity", v))} for v in UNIT_SPEEDS]
    speeds += [{"what": f"{e.type} at pitch 0 (speed {e.v:.4f})", "rescaled": e.v,
                "physical": float(sc.to_physical("velocity", e.v))} for e in eqs]
    times = [{"what": f"{t:g}", "rescaled": t, "physical": float(sc.to_physical("time", t))} for t in UNIT_TIMES]
    return {"physical": phys.as_dict(), "velocity_scale": sc.velocity, "time_scale": sc.time,
            "length_scale": sc.length, "speeds": speeds, "times": times,
            "figure": epsilon_plot(phys.epsilon, sp.name, f"{sp.id}-eps", data_dir)}


def command_name(sp) -> str:
    """How a command line names the species: a built-in by its id, a user's species by its file's name (the
    commands run in the file's folder; a page never shows a path of the machine it was made on), quoted for
    a shell."""
    return shlex.quote(sp.id if sp.file is None else sp.file.name)


def provenance(sp, data_dir=None) -> dict:
    summary = sp.as_dict(data_dir)
    files = [{"name": n, "sha256": _file_sha256(p)} for n, p in zip(summary["files"], sp.data_files(data_dir))]
    data = [] if data_dir is None else ["--data", str(data_dir)]
    d = " ".join(data)
    d = (" " + d) if d else ""
    # a user's species is named by its file (relative to where the report was made, else its name), which
    # every command accepts; a built-in by its id
    name = command_name(sp)
    cmds = [f"glide coefficients {name}{d}", f"glide bifurcation {name}{d}",
            f"glide equilibria {name} --pitch 0{d}", f"glide vpd {name} --pitch 0 --out {sp.id}_vpd.svg{d}",
            f"glide linearize {name}{d}", f"glide fmu build {name}{d}",
            f"glide report {name}{d}"]
    return {"files": files, "recipe": summary["recipe"], "version": __version__,
            "user_file": None if sp.file is None else sp.file.name,
            "user_file_sha256": None if sp.file is None else _file_sha256(sp.file),
            "computed": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commands": cmds}


# --- the page --------------------------------------------------------------------------------------------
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


def pitch_history_section(sp, model, diag, files_dir, data_dir=None) -> dict:
    """The pitch histories of the 15 filmed trials with the pooled coefficients (the kinematic squirrel's page
    only; issue 23): a table, the mean pitch with its interval, an overview figure and, per trial, the history,
    its path over the bifurcation diagram and its velocity polar diagram at its mean pitch. The 45 figures of
    the trials are SVG files in ``files_dir/pitch_histories/`` (inline they would add 5.6 MB to the page).
    ``{"na": why}`` elsewhere, or when the fits fail (the page never fails because of this section)."""
    import logging

    if sp.id != "kinematic_squirrel":
        return {"na": "Pitch histories are estimated for the filmed glides, on the kinematic squirrel's page "
                      "(glide pitch-history TRIAL --coefficients SPECIES fits them with any species' curves)."}
    from ..analysis.pitch_history import trial_histories
    from . import pitch_history_figures as pf

    try:
        import os

        # the longest section of any page (15 fits of about 10 s): its trials on two cores
        res = trial_histories(species=model, data_dir=data_dir, jobs=min(2, os.cpu_count() or 1))
    except Exception as exc:  # noqa: BLE001  the section says why; the rest of the page stands
        logging.getLogger(__name__).warning("species %s: the pitch histories failed: %s", sp.id, exc)
        return {"na": f"The pitch histories could not be computed: {exc}"}
    d = res.as_dict(series=False)
    trials = []
    for h in res.histories:
        name = f"pitch_histories/trial_{int(h.trial)}"
        what = f"trial {int(h.trial)}"
        trials.append({"trial": h.trial, "summary": h.summary(),
                       "history": sf.link(pf.history_figure(h), files_dir, sp.id, name + "_history",
                                          f"pitch history and velocities of {what}"),
                       "bifurcation": sf.link(pf.bifurcation_path_figure(h, model, diag), files_dir, sp.id,
                                              name + "_bifurcation",
                                              f"{what} on the pitch bifurcation diagram"),
                       "vpd": sf.link(pf.vpd_history_figure(h, model, data_dir=data_dir), files_dir, sp.id,
                                      name + "_vpd", f"{what} on the velocity polar diagram")})
    h0 = res.histories[0]
    return {"rows": d["rows"], "mean_pitch_deg": d["mean_pitch_deg"],
            "mean_pitch_interval_deg": d["mean_pitch_interval_deg"],
            "binned_mean_pitch_deg": d["binned_mean_pitch_deg"],
            "binned_mean_pitch_interval_deg": d["binned_mean_pitch_interval_deg"],
            "constant_pitch_deg": d["constant_pitch_deg"], "constant_pitch_interval_deg": d["constant_pitch_interval_deg"],
            "mean_error_reduction": d["mean_error_reduction"], "knot_spacing_s": h0.spline.spacing,
            "window_deg": list(h0.effort.window_deg),
            "unreliable": [int(h.trial) for h in res.histories if h.fit_check is not None and not h.fit_check.reliable],
            "overview": sf.embed(pf.overview_figure(res.histories), f"{sp.id}-pitch-histories"), "trials": trials,
            "command": f"glide pitch-history all --out pitch_histories{'' if data_dir is None else ' --data ' + str(data_dir)}"}


#: resamples of the uncertainty shown on a report page (glide uncertainty computes more: default 1000)
REPORT_RESAMPLES = 200


def uncertainty_section(sp, data_dir=None, digitisation=None, ev=None) -> dict | None:
    """The bootstrap (kinematic squirrel) or the digitisation check (species fitted to digitised points:
    ``digitisation`` = ('relative', f) or ('absolute', (e_cl, e_cd)), default the species file's setting, else
    2 % of each point's magnitude), with REPORT_RESAMPLES resamples, serially; None where neither applies
    (constants, single trials). A check that cannot be computed gives ``{"na": why}``: the page never fails
    because of its uncertainty section."""
    import logging

    from ..analysis.uncertainty import bootstrap_kinematic, describe_error, digitisation_check

    asked = digitisation is not None  # the report's --digitisation-error, over the species' own error model
    try:
        if sp.kinematics is not None and sp.trial is None:
            r = bootstrap_kinematic(REPORT_RESAMPLES, seed=0, data_dir=data_dir)
            what = (f"{REPORT_RESAMPLES} bootstrap resamples of the {len(r.trials)} filmed trials (seed 0; "
                    f"more with: glide uncertainty {command_name(sp)})")
        elif sp.recipe is not None:
            errors = sp.point_errors(data_dir)
            points = errors.as_dict()
            if digitisation is None and errors.kind == "computed":
                return {"points": points, "method": "", "computed": True, "evidence": _evidence_summary(ev)}
            if digitisation is None and errors.kind == "measured":
                if np.ndim(errors.size[0]) or np.ndim(errors.size[1]):
                    return {"points": points, "method": "", "computed": False, "evidence": _evidence_summary(ev),
                            "na_check": "the refits with the standard deviation of each point are the evidence "
                                        "ensemble's (the table above); no separate check"}
                digitisation = ("absolute", tuple(float(x) for x in errors.size))
            kind, size = digitisation or sp.digitisation or ("relative", 0.02)
            r = digitisation_check(sp, REPORT_RESAMPLES, size if kind == "relative" else None, seed=0,
                                   data_dir=data_dir, absolute=size if kind == "absolute" else None)
            what = (f"{REPORT_RESAMPLES} refits with {describe_error(r.error)} (seed 0; more with: glide "
                    f"uncertainty {command_name(sp)})")
            if errors.kind == "measured" and digitisation == ("absolute", tuple(float(x) for x in errors.size)):
                what = what.replace("digitisation errors", "measurement errors (the sd of the species file)")
        else:
            return None
        d = r.as_dict()
    except Exception as exc:  # noqa: BLE001  the section says why; the rest of the page stands
        logging.getLogger(__name__).warning("species %s: the uncertainty section failed: %s", sp.id, exc)
        return {"na": f"The uncertainty analysis could not be computed: {exc}"}
    s = d["summary"]
    if not s["succeeded"]:
        return {"na": f"The uncertainty analysis has no result: all {s['resamples']} resamples failed ("
                      + "; ".join(s["failures"][:2]) + ")."}
    points = sp.point_errors(data_dir).as_dict()
    if asked and sp.recipe is not None:
        points = dict(points, text=describe_error(r.error) + " (as asked for this report)")
    return {"method": what, "summary": s, "features": d["features"], "bands": d["bands"],
            "sem_comparison": d["sem_comparison"], "points": points, "evidence": _evidence_summary(ev)}


def _evidence_summary(ev) -> dict | None:
    if ev is None:
        return None
    d = ev.as_dict()
    return {k: d[k] for k in ("members", "succeeded", "failed", "fits", "seconds", "robust_at")}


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
