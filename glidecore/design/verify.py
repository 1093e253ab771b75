"""Verification that does not trust the optimiser: glide's ordinary analysis of the written species.

:func:`verify` takes any coefficient model (for a design: the species of :mod:`glidecore.design.output`,
the one the written species file gives when :func:`glidecore.species.load_species_file` loads it like any
user species, so its curves are the spline fitted to the written points, not the optimiser's) and checks each
target with :func:`~glidecore.analysis.equilibria.equilibria`,
:func:`~glidecore.analysis.bifurcation.critical_points` and :func:`~glidecore.analysis.basins.basins`:
glide angles to the stated tolerance, types exactly (eq 2.11-2.12), margins, fold pitches, Hopf points and
their criticality, saddles in a window (exactly, from the folds: between two folds the branch is monotone in
pitch), basin fractions. Each check is a :class:`Row`: target, what, wanted, achieved, met. The limits are
checked on a 0.05-deg grid against the base curves.

:func:`robustness` asks how often each target survives random smooth perturbations of the written curves
of a stated size (a manufacturing tolerance), with the machinery of ``glide uncertainty``: the written
points perturbed by :func:`glidecore.aero.digitisation.perturb_points` (CL by a fraction of its
magnitude with a 10 % floor, CD multiplicatively) with smooth random fields instead of independent noise,
the species' recipe refitted, the same checks, as tasks of :func:`glidecore.analysis.tasks.run_tasks`;
frequencies and 5-95 % intervals of the achieved values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GlideError

DEG = 180.0 / math.pi
#: pitches checked inside a bistable window (besides its ends)
WINDOW_PITCHES = 21
#: a verified glide angle of a basin target: the stable equilibrium within this many degrees of the wanted one
BASIN_MATCH_DEG = 1.0


@dataclass
class Row:
    """One check of one target: ``value`` is the number behind ``achieved`` (for intervals), or None."""

    target: str
    what: str
    wanted: str
    achieved: str
    met: bool
    value: float | None = None

    def as_dict(self) -> dict:
        return {"target": self.target, "what": self.what, "wanted": self.wanted, "achieved": self.achieved,
                "met": bool(self.met), "value": None if self.value is None or not math.isfinite(self.value)
                else float(self.value)}


def _eqs(model, pitch_deg):
    from ..analysis.equilibria import equilibria

    return equilibria(model, math.radians(pitch_deg))


def _type_ok(wanted: str, got: str) -> bool:
    return got == wanted or (wanted == "stable" and got.startswith("stable"))


def _slowest(e) -> float:
    return float(np.max(np.real(e.eigenvalues)))


def _damping(e) -> float:
    lam = e.eigenvalues[0]
    return float(-lam.real / abs(lam)) if abs(lam) > 0 else math.nan


def check_equilibrium(model, t) -> list[Row]:
    v = t.values
    eqs = _eqs(model, v["pitch_deg"])
    rows = []
    want = f"{v['type']} at {v['gamma_deg']:g} +- {v['tolerance_deg']:g} deg"
    if not eqs:
        return [Row(t.name, f"equilibrium at pitch {v['pitch_deg']:g} deg", want, "no equilibrium at this pitch",
                    False)]
    e = min(eqs, key=lambda q: abs(q.gamma * DEG - v["gamma_deg"]))
    g = e.gamma * DEG
    ok = abs(g - v["gamma_deg"]) <= v["tolerance_deg"] and _type_ok(v["type"], e.type)
    rows.append(Row(t.name, f"equilibrium at pitch {v['pitch_deg']:g} deg", want, f"{e.type} at {g:.4f} deg", ok,
                    g))
    if v.get("max_real") is not None:
        re = _slowest(e)
        rows.append(Row(t.name, "stability margin: largest Re(lambda)", f"<= {v['max_real']:g}", f"{re:.4g}",
                        re <= v["max_real"], re))
    if v.get("damping") is not None:
        z = _damping(e)
        d0, d1 = v["damping"]
        rows.append(Row(t.name, "damping ratio", f"{d0:g} to {d1:g}", f"{z:.4g}",
                        e.type == "stable focus" and d0 <= z <= d1, z))
    if v.get("alone"):
        others = [q for q in eqs if q is not e and q.type.startswith("stable")]
        rows.append(Row(t.name, f"the only stable glide at pitch {v['pitch_deg']:g} deg", "no other",
                        "none" if not others else ", ".join(f"{q.type} at {q.gamma * DEG:.2f} deg" for q in others),
                        not others, float(len(others))))
    return rows


def _bifurcation(model):
    from ..analysis.bifurcation import critical_points

    return critical_points(model)


def _critical_alphas(model, diag):
    """Sorted (alpha, kind) of every fold and branch end: between two neighbours the branch is monotone."""
    from ..analysis.equilibria import branch_intervals

    pts = [(f.alpha, "fold") for f in diag.folds]
    for lo, hi, *_ in branch_intervals(model):
        pts += [(lo, "end"), (hi, "end")]
    return sorted(pts)


def branch_segments(model, diag=None) -> list[dict]:
    """The monotone pieces of the branch: alpha range, pitch range (deg), whether saddle (Delta < 0) and
    whether stable (tau > 0 and Delta > 0 at every sample), with the Hopf points inside."""
    from ..analysis.equilibria import branch_intervals, equilibrium_state, tau_delta

    diag = diag or _bifurcation(model)
    out = []
    for lo, hi, *_ in branch_intervals(model):
        cuts = sorted([lo, hi] + [f.alpha for f in diag.folds if lo < f.alpha < hi])
        for a, b in zip(cuts[:-1], cuts[1:]):
            s = np.linspace(a, b, 41)[1:-1]
            tau, delta = tau_delta(model, s)
            th = np.array([float(equilibrium_state(model, x)[1]) for x in (a, b)]) * DEG
            hopf = [h for h in diag.hopf if a < h.alpha < b]
            out.append({"alpha_deg": (a * DEG, b * DEG), "pitch_deg": (float(min(th)), float(max(th))),
                        "pitch_ends_deg": (float(th[0]), float(th[1])),
                        "saddle": bool(np.median(delta) < 0), "stable": bool(np.all(tau > 0) and np.all(delta > 0)),
                        "hopf": hopf})
    return out


def fold_pairs(diag) -> list:
    """Neighbouring folds along the branch, a max-pitch fold followed (in alpha) by a min-pitch fold: the ends
    of a lower and an upper stable branch with the saddles between (a hysteresis window)."""
    folds = sorted(diag.folds, key=lambda f: f.alpha)
    return [(a, b) for a, b in zip(folds[:-1], folds[1:]) if a.kind == "max pitch" and b.kind == "min pitch"]


def bistable_folds(spec, t, diag):
    """The (max-pitch fold, min-pitch fold) pair of the bistable target ``t`` in ``diag``: the pair nearest its
    fold pitches; with the actuation objective (the folds free in the window) the narrowest pair within the
    window that is at least the objective's ``min_width_deg`` wide. None if there is none."""
    v = t.values
    p1, p2 = v["pitch_deg"]
    tol = v["tolerance_deg"]
    pairs = fold_pairs(diag)
    free = spec.objective["kind"] == "actuation" and spec.objective.get("target") == t.name
    if free:
        w = spec.objective["min_width_deg"]
        ok = [(a, b) for a, b in pairs if p1 - tol <= b.pitch * DEG and a.pitch * DEG <= p2 + tol
              and (a.pitch - b.pitch) * DEG >= w - tol]
        return min(ok, key=lambda ab: ab[0].pitch - ab[1].pitch) if ok else None
    if not pairs:
        return None
    return min(pairs, key=lambda ab: abs(ab[0].pitch * DEG - p2) + abs(ab[1].pitch * DEG - p1))


def check_bistable(model, t, diag=None, spec=None) -> list[Row]:
    v = t.values
    p1, p2 = v["pitch_deg"]
    tol = v["tolerance_deg"]
    diag = diag or _bifurcation(model)
    free = spec is not None and spec.objective["kind"] == "actuation" and spec.objective.get("target") == t.name
    pair = bistable_folds(spec, t, diag) if spec is not None else None
    if spec is None:
        from types import SimpleNamespace

        pair = bistable_folds(SimpleNamespace(objective={"kind": "change"}), t, diag)
    rows = []
    if pair is None:
        want = (f"within {p1:g} to {p2:g} deg, at least {spec.objective['min_width_deg']:g} deg apart" if free
                else f"at {p2:g} and {p1:g} +- {tol:g} deg")
        return [Row(t.name, "a max-pitch fold followed along the branch by a min-pitch fold", want,
                    "no such pair of folds", False)]
    f_hi, f_lo = pair
    if free:
        w = (f_hi.pitch - f_lo.pitch) * DEG
        rows.append(Row(t.name, "the window between the folds (minimised)", f"within {p1:g} to {p2:g} deg, at "
                        f"least {spec.objective['min_width_deg']:g} deg wide",
                        f"{f_lo.pitch * DEG:.4f} to {f_hi.pitch * DEG:.4f} deg ({w:.4f} deg)", True, w))
    else:
        for f, p, kind in ((f_hi, p2, "max-pitch"), (f_lo, p1, "min-pitch")):
            rows.append(Row(t.name, f"{kind} fold", f"at {p:g} +- {tol:g} deg",
                            f"{f.pitch * DEG:.4f} deg (glide angle {f.gamma * DEG:.2f} deg)",
                            abs(f.pitch * DEG - p) <= tol, f.pitch * DEG))
    w_lo, w_hi = f_lo.pitch * DEG, f_hi.pitch * DEG
    inside = np.linspace(w_lo, w_hi, WINDOW_PITCHES + 2)[1:-1]
    counts = [sum(e.type.startswith("stable") for e in _eqs(model, p)) for p in inside]
    rows.append(Row(t.name, f"stable glides at {WINDOW_PITCHES} pitches between the folds", ">= 2 at each",
                    f"{min(counts)} to {max(counts)}", min(counts) >= 2, float(min(counts))))
    segs = branch_segments(model, diag)
    lower = next((s for s in segs if abs(s["alpha_deg"][1] - f_hi.alpha * DEG) < 1e-6), None)
    upper = next((s for s in segs if abs(s["alpha_deg"][0] - f_lo.alpha * DEG) < 1e-6), None)
    lf, ut = v["lower_from_deg"], v["upper_to_deg"]
    ok, reach = _stable_part(model, lower, diag, lf, "lower")
    got = "no such branch" if reach is None else f"stable from {reach:.3f} deg"
    rows.append(Row(t.name, f"the branch ending at the {w_hi:.2f} deg fold", f"stable from {lf:g} deg up to the fold",
                    got, ok, reach))
    ok, reach = _stable_part(model, upper, diag, ut, "upper")
    got = "no such branch" if reach is None else f"stable up to {reach:.3f} deg"
    rows.append(Row(t.name, f"the branch starting at the {w_lo:.2f} deg fold", f"stable from the fold up to {ut:g} deg",
                    got, ok, reach))
    return rows


#: samples of a branch piece in the bistable check
PART_SAMPLES = 401


def _stable_part(model, seg, diag, pitch, side):
    """Whether the monotone piece ``seg`` is stable from its fold out to ``pitch``: the lower branch from
    ``pitch`` up to the fold at its end, the upper one from the fold at its start up to ``pitch`` (what the
    target asks; beyond that the branch may lose stability). Walking away from the fold on PART_SAMPLES
    samples, the stable part ends at the first sample with tau <= 0 or Delta <= 0 or at a Hopf point.
    (ok, reach): the pitch the stable part reaches (None without the piece), and whether that is ``pitch``."""
    from ..analysis.equilibria import equilibrium_state, tau_delta

    if seg is None:
        return False, None
    a, b = (x / DEG for x in seg["alpha_deg"])
    al = np.linspace(a, b, PART_SAMPLES)
    if side == "lower":
        al = al[::-1]  # walk away from the fold (at b) towards smaller angles
    al = al[1:]  # the fold itself has Delta = 0
    th = np.array([float(equilibrium_state(model, x)[1]) for x in al]) * DEG
    tau, delta = tau_delta(model, al)
    good = (tau > 0) & (delta > 0)
    stop = al.size
    bad = np.flatnonzero(~good)
    if bad.size:
        stop = int(bad[0])
    for h in diag.hopf:  # a Hopf point ends the stable part too
        if min(a, b) < h.alpha < max(a, b):
            k = int(np.argmin(np.abs(al - h.alpha)))
            stop = min(stop, k)
    if stop == 0:
        return False, float(th[0])
    part = th[:stop]
    reach = float(np.min(part)) if side == "lower" else float(np.max(part))
    ok = reach <= pitch + 1e-9 if side == "lower" else reach >= pitch - 1e-9
    return ok, reach


def check_sensitivity(model, t) -> list[Row]:
    from ..analysis.equilibria import equilibria

    v = t.values
    a, b = v["pitch_deg"]
    eqs = _eqs(model, a)
    if not eqs:
        return [Row(t.name, f"branch through {v['gamma_deg']:g} deg at pitch {a:g} deg", "exists", "no equilibrium",
                    False)]
    e = min(eqs, key=lambda q: abs(q.gamma * DEG - v["gamma_deg"]))
    rows = [Row(t.name, f"branch through {v['gamma_deg']:g} deg at pitch {a:g} deg", f"within 0.5 deg",
                f"{e.gamma * DEG:.4f} deg", abs(e.gamma * DEG - v["gamma_deg"]) <= 0.5, e.gamma * DEG)]
    sens, prev, lost = [], e, None
    for p in np.linspace(a, b, 41):
        cand = equilibria(model, math.radians(p))
        if not cand:
            lost = p
            break
        q = min(cand, key=lambda c: abs(c.gamma - prev.gamma))
        if abs(q.gamma - prev.gamma) * DEG > 2.0:
            lost = p
            break
        sens.append(q.sensitivity)
        prev = q
    lo_w, hi_w = v.get("min", -math.inf), v.get("max", math.inf)
    if lost is not None:
        rows.append(Row(t.name, f"d gamma*/d theta from {a:g} to {b:g} deg", f"{lo_w:g} to {hi_w:g}",
                        f"the branch ends near pitch {lost:.2f} deg", False))
        return rows
    s = np.asarray(sens, float)
    rows.append(Row(t.name, f"d gamma*/d theta from {a:g} to {b:g} deg", f"{lo_w:g} to {hi_w:g}",
                    f"{np.min(s):.4g} to {np.max(s):.4g}", bool(np.all(s >= lo_w) and np.all(s <= hi_w)),
                    float(np.max(np.abs(s)))))
    return rows


def check_hopf(model, t, diag=None) -> list[Row]:
    v = t.values
    a, b = v["pitch_deg"]
    diag = diag or _bifurcation(model)
    hs = [h for h in diag.hopf if a - 1e-9 <= h.pitch * DEG <= b + 1e-9]
    got = ", ".join(f"{h.criticality} at {h.pitch * DEG:.3f} deg" for h in hs) or "none"
    if v["count"] == 0:
        return [Row(t.name, f"Hopf points at pitch {a:g} to {b:g} deg", "none", got, not hs, float(len(hs)))]
    want = f"one{' ' + v['criticality'] if v['criticality'] else ''}"
    ok = len(hs) == 1 and (v["criticality"] is None or hs[0].criticality == v["criticality"])
    return [Row(t.name, f"Hopf points at pitch {a:g} to {b:g} deg", want, got, ok,
                hs[0].pitch * DEG if len(hs) == 1 else None)]


def saddle_pitches(model, diag=None) -> list[tuple[float, float]]:
    """The pitch intervals (deg) at which the branch has a saddle, exactly (from its monotone pieces)."""
    return [s["pitch_deg"] for s in branch_segments(model, diag) if s["saddle"]]


def check_no_saddle(model, t, diag=None) -> list[Row]:
    a, b = t.values["pitch_deg"]
    hit = [(lo, hi) for lo, hi in saddle_pitches(model, diag) if lo <= b and hi >= a]
    got = "none" if not hit else "saddles at pitches " + ", ".join(f"{lo:.3f} to {hi:.3f} deg" for lo, hi in hit)
    worst = max([min(hi, b) - max(lo, a) for lo, hi in hit], default=0.0)
    return [Row(t.name, f"saddles at pitch {a:g} to {b:g} deg", "none", got, not hit, worst)]


def basin_fraction(model, t) -> tuple[float, str]:
    """The fraction of the target's launches that reach the wanted stable glide (or any), and what they reach."""
    from ..analysis.basins import basins, launch_grid

    v = t.values
    vx, vz = launch_grid(v["vx"], v["vz"])
    b = basins(model, math.radians(v["pitch_deg"]), vx, vz)
    if v.get("gamma_deg") is None:
        frac = float(np.mean(b.outcome >= 0))
        return frac, f"{100 * frac:.1f} % reach a stable glide"
    ks = [k for k, e in enumerate(b.attractors) if abs(e.gamma * DEG - v["gamma_deg"]) <= BASIN_MATCH_DEG]
    if not ks:
        return 0.0, f"no stable glide within {BASIN_MATCH_DEG:g} deg of {v['gamma_deg']:g} deg"
    frac = float(np.mean(np.isin(b.outcome, ks)))
    return frac, f"{100 * frac:.1f} % reach the glide at {b.attractors[ks[0]].gamma * DEG:.2f} deg"


def check_basin(model, t) -> list[Row]:
    v = t.values
    frac, text = basin_fraction(model, t)
    n = v["vx"][2] * v["vz"][2]
    return [Row(t.name, f"take-off launches at pitch {v['pitch_deg']:g} deg ({n})", f">= {100 * v['fraction_min']:g} %",
                text, frac >= v["fraction_min"] - 1e-12, frac)]


def check_limits(spec, base, model) -> list[Row]:
    """The limits on a 0.05-deg grid of the model's range, against the base curves."""
    lim = spec.limits
    lo, hi = model.alpha_range
    a = np.linspace(lo, hi, max(8, int(round((hi - lo) * DEG / 0.05)) + 1))
    L0, D0 = base.clcd(a)
    L1, D1 = model.clcd(a)
    rows = []
    slack = 1e-6

    def row(key, what, wanted, worst, ok, value):
        rows.append(Row(f"limit {key}", what, wanted, worst, bool(ok), value))

    if "cl_change" in lim:
        m = float(np.max(np.abs(L1 - L0)))
        row("cl_change", "largest |Delta CL|", f"<= {lim['cl_change']:g}", f"{m:.4g}", m <= lim["cl_change"] + slack, m)
    if "cl_change_relative" in lim:
        r = float(np.max(np.abs(L1 - L0) / np.maximum(np.abs(L0), 0.1 * np.max(np.abs(L0)))))
        row("cl_change_relative", "largest |Delta CL| / |CL| (10 % floor)", f"<= {lim['cl_change_relative']:g}",
            f"{r:.4g}", r <= lim["cl_change_relative"] + slack, r)
    if "cd_change" in lim:
        m = float(np.max(np.abs(D1 - D0)))
        row("cd_change", "largest |Delta CD|", f"<= {lim['cd_change']:g}", f"{m:.4g}", m <= lim["cd_change"] + slack, m)
    if "cd_change_relative" in lim:
        r = float(np.max(np.abs(D1 - D0) / D0))
        row("cd_change_relative", "largest |Delta CD| / CD", f"<= {lim['cd_change_relative']:g}", f"{r:.4g}",
            r <= lim["cd_change_relative"] + slack, r)
    cd_min = lim.get("cd_min", 0.5 * float(np.min(D0)))
    m = float(np.min(D1))
    row("cd_min", "smallest CD", f">= {cd_min:.4g}", f"{m:.4g}", m >= cd_min - slack, m)
    if "max_ld" in lim:
        r = float(np.max(L1 / D1))
        row("max_ld", "largest CL/CD", f"<= {lim['max_ld']:g}", f"{r:.4g}", r <= lim["max_ld"] * (1 + 1e-4), r)
    for key, which in (("cl_slope", 0), ("cd_slope", 1)):
        if key in lim:
            s = model.cl(a, 1) if which == 0 else model.cd(a, 1)
            s0, s1 = lim[key]
            row(key, f"d{'CL' if which == 0 else 'CD'}/d alpha (per rad)", f"{s0:g} to {s1:g}",
                f"{np.min(s):.4g} to {np.max(s):.4g}", np.min(s) >= s0 - 1e-3 and np.max(s) <= s1 + 1e-3,
                float(np.max(np.abs(s))))
    for key, which in (("cl_curvature", 0), ("cd_curvature", 1)):
        if key in lim:
            s = model.cl(a, 2) if which == 0 else model.cd(a, 2)
            k = float(np.max(np.abs(s)))
            row(key, f"|d2{'CL' if which == 0 else 'CD'}/d alpha2| (per rad^2)", f"<= {lim[key]:g}", f"{k:.4g}",
                k <= lim[key] * 1.01, k)
    return rows


def verify(spec, model, base=None, limits: bool = True, basins: bool = True) -> list[Row]:
    """Every target of ``spec`` checked on ``model`` by glide's own analysis (and the limits against ``base``)."""
    rows = []
    diag = None
    for t in spec.targets:
        try:
            if t.kind == "equilibrium":
                rows += check_equilibrium(model, t)
            elif t.kind == "basin":
                if basins:
                    rows += check_basin(model, t)
            else:
                if diag is None:
                    diag = _bifurcation(model)
                if t.kind == "bistable":
                    rows += check_bistable(model, t, diag, spec)
                elif t.kind == "sensitivity":
                    rows += check_sensitivity(model, t)
                elif t.kind == "hopf":
                    rows += check_hopf(model, t, diag)
                else:
                    rows += check_no_saddle(model, t, diag)
        except GlideError as exc:
            rows.append(Row(t.name, t.describe(), "analysable", f"the analysis failed: {exc}", False))
    if limits and base is not None:
        rows += check_limits(spec, base, model)
    return rows


def all_met(rows) -> bool:
    return all(r.met for r in rows)


# --- robustness ---------------------------------------------------------------------------------------------
def smooth_noise(alpha_deg: np.ndarray, n: int, correlation_deg: float, rng) -> np.ndarray:
    """``n`` draws of a smooth Gaussian field on ``alpha_deg`` with unit variance at every point (squared
    exponential correlation of length ``correlation_deg``): rows of shape (n, len(alpha_deg))."""
    a = np.asarray(alpha_deg, float)
    K = np.exp(-0.5 * ((a[:, None] - a[None, :]) / correlation_deg) ** 2)
    w, V = np.linalg.eigh(K)
    w = np.clip(w, 0.0, None)
    keep = w > 1e-10 * w.max()
    F = V[:, keep] * np.sqrt(w[keep])
    z = rng.standard_normal((n, int(keep.sum()))) @ F.T
    return z / np.sqrt(np.maximum(np.sum(F * F, axis=1), 1e-300))


def _robust_chunk(noises, shared):
    from dataclasses import replace

    from ..aero.digitisation import perturb_points
    from ..aero.fitting import model_from_raw

    recipe, raw, error, spec, loose = shared
    out = []
    for z in noises:
        try:
            m = model_from_raw(recipe, perturb_points(raw, z, error), "perturbed")
            strict = [r.as_dict() for r in verify(spec, m, limits=False)]
            # only the targets with a tolerance differ when loosened (a basin is not computed twice)
            widened = {t.name for t in loose.targets if "tolerance_deg" in t.values}
            sub = replace(loose, targets=tuple(t for t in loose.targets if t.name in widened))
            lrows = [r.as_dict() for r in verify(sub, m, limits=False)] if widened else []
            out.append((strict, [r for r in strict if r["target"] not in widened] + lrows))
        except GlideError as exc:
            out.append(str(exc))
    return out


#: the robustness check's 'survives' tolerance: the feature is there, with its type, within this many degrees
SURVIVES_DEG = 1.0


def loosened(spec):
    """``spec`` with the glide-angle and fold tolerances widened to SURVIVES_DEG: whether the *features*
    (types, folds, windows) survive, apart from the exact numbers."""
    from dataclasses import replace

    targets = []
    for t in spec.targets:
        v = dict(t.values)
        if "tolerance_deg" in v:
            v["tolerance_deg"] = max(v["tolerance_deg"], SURVIVES_DEG)
        targets.append(replace(t, values=v))
    return replace(spec, targets=tuple(targets))


def robustness(spec, species, samples: int | None = None, size: float | None = None, seed: int | None = None,
               correlation_deg: float | None = None, executor: str = "serial", workers=None, scheduler=None,
               progress: bool = False, force: bool = False, points=None) -> dict:
    """How often each target of ``spec`` survives ``samples`` smooth random perturbations of the curves of
    ``species`` (the written design), of relative ``size`` (defaults from the design's [robustness]).
    ``points``: the species' points when they are in memory (a :class:`~glidecore.aero.fitting.RawCurves`,
    what its files hold); by default they are read from its files."""
    from ..aero.fitting import read_raw
    from ..analysis.tasks import run_tasks
    from ..aero.digitisation import describe_error, digitisation_error
    from ..analysis.uncertainty import check_seed
    from ..io.limits import MAX_SWEEP_TASKS, check_size

    r = spec.robustness
    samples = r["samples"] if samples is None else samples
    size = r["size"] if size is None else size
    seed = check_seed(r["seed"] if seed is None else seed)
    corr = r["correlation_deg"] if correlation_deg is None else correlation_deg
    check_size("robustness samples", samples, MAX_SWEEP_TASKS, bytes_each=4096, force=force,
               seconds_each=1.0)  # a refit and the verification of every target: about 1 s each
    error = digitisation_error(size)
    raw = read_raw(species.recipe, species._base()) if points is None else points
    if not (raw.lift_alpha_deg.size == raw.drag_alpha_deg.size):
        raise GlideError("robustness needs the lift and drag points at the same angles")
    rng = np.random.default_rng(seed)
    z = np.hstack([smooth_noise(raw.lift_alpha_deg, samples, corr, rng),
                   smooth_noise(raw.drag_alpha_deg, samples, corr, rng)]) if samples else np.zeros((0, 0))
    failures = []
    results = run_tasks(_robust_chunk, list(z), (species.recipe, raw, error, spec, loosened(spec)), executor,
                        workers, scheduler, progress, chunk=5, desc="robustness",
                        on_failure=lambda k, why: failures.append((k, why))) if samples else []
    ok = [x for x in results if not isinstance(x, str)]
    errors = sorted({x for x in results if isinstance(x, str)})
    per = []
    for t in spec.targets:
        met = [all(row["met"] for row in strict if row["target"] == t.name) for strict, _ in ok]
        survives = [all(row["met"] for row in loose if row["target"] == t.name) for _, loose in ok]
        values = {}
        for strict, _ in ok:
            for row in strict:
                if row["target"] == t.name and row["value"] is not None:
                    values.setdefault(row["what"], []).append(row["value"])
        intervals = {w: [float(np.percentile(v, 5)), float(np.percentile(v, 95))] for w, v in values.items()
                     if len(v) >= 5}
        per.append({"target": t.name, "description": t.describe(),
                    "frequency": float(np.mean(met)) if met else math.nan, "n": int(sum(met)),
                    "survives": float(np.mean(survives)) if survives else math.nan, "n_survives": int(sum(survives)),
                    "n_ok": len(ok), "intervals_5_95": intervals})
    return {"samples": int(samples), "succeeded": len(ok), "failed": int(samples) - len(ok),
            "failures": (errors + [f"task {k}: {w}" for k, w in failures])[:5], "size": float(size),
            "survives_deg": SURVIVES_DEG,
            "correlation_deg": float(corr), "seed": int(seed), "executor": executor,
            "perturbation": describe_error(error).replace("Gaussian digitisation errors",
                                                          f"smooth Gaussian perturbations (correlation length "
                                                          f"{corr:g} deg)"),
            "targets": per}
