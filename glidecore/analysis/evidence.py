"""Evidence for every fold and Hopf point: how often an ensemble of plausible fits of the same data has it.

A fold or Hopf point of one fit (:func:`~glidecore.analysis.bifurcation.critical_points`) is a property of
the data only if the fits the data allow agree on it. :func:`evidence` refits the species' points
``n`` times (seeded) and locates the folds and Hopf points of every refit. Member ``i`` of the ensemble
combines three choices:

the data's own error model
    a draw of the points' noise (:class:`PointErrors`: measured points with their standard deviations,
    digitised points with 2 % of their magnitude, or none for a computed polar);
another reasonable fit
    the fits of :func:`fit_choices`, in turn: the species' own spline, a spline of the other degree (quintic,
    or cubic for a quintic species; the quintic's continuous third derivative is what the first Lyapunov
    coefficient, SI eq 6.39, needs), and for scattered points half and twice the smoothing, for clean
    points the monotone (PCHIP) and the interpolating cubic;
thinning or leave-points-out
    every 8th member uses all points, every 8th (shifted by 4) every other point (alternately the even and
    the odd ones: ringing between sparse points), the others drop each interior point with probability
    :data:`DROP` (at least one: a feature made by one point disappears whenever that point is left out).

The ends of every curve are always kept (the data range does not change). A member whose fit fails (too few
points, drag not positive) is counted as failed, never silently dropped.

For each fold (of the same kind, maximum or minimum of pitch) and Hopf point of the species' own fit, a member
*has* it when one of its points of the same kind lies within :data:`PITCH_WINDOW_DEG` in pitch and
:data:`ALPHA_WINDOW_DEG` in angle of attack (each member's points are matched one to one, nearest first).
The result gives the probability that the point exists (the fraction of the members that succeeded which
have it), the 5-95 % interval of its pitch, glide angle and angle of attack over those members (widened for
the ensemble's finite size, :func:`_interval`), and for a Hopf point the fraction of them with the same
criticality. A point is called *robust* only when it exists in at
least :data:`ROBUST` of the ensemble, and a Hopf point's criticality *confirmed* only when at least
:data:`ROBUST` of the members that have it agree.

Angles in radians inside; ``as_dict`` in degrees.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..aero.errormodel import PointErrors  # noqa: F401  (re-exported: the error model of the points)
from ..errors import GlideError, ParameterError

DEG = 180.0 / math.pi
#: the share of the ensemble in which a point must exist to be called robust
ROBUST = 0.95
#: the window around a point of the species' fit within which a member's point of the same kind is the same
PITCH_WINDOW_DEG = 1.0
ALPHA_WINDOW_DEG = 2.0
#: probability with which a member leaves out each interior point
DROP = 0.1
#: the midpoints' standard deviation in units of the interpolants' disagreement there (two interpolants that
#: agree can both be wrong: their difference is a lower bound of the error between the points)
BETWEEN_SD = 3.0
#: ensemble size of the report, the CLI and :func:`evidence` by default
N_MEMBERS = 160


@dataclass
class Member:
    """One refit of the ensemble: its fit and subset, and its points [(kind, pitch, alpha, gamma, detail)]."""

    fit: str
    subset: str
    points: list = field(default_factory=list)
    error: str = ""


@dataclass
class PointEvidence:
    """The evidence for one fold or Hopf point of the species' fit (angles in degrees).

    ``kind`` 'fold' or 'hopf'; ``detail`` the fold's kind or the Hopf point's criticality; ``probability`` the
    share of the ensemble that has the point; ``pitch_interval_deg`` etc. the 5-95 % intervals over the
    members that have it (None when fewer than 2 have it); ``criticality_agreement`` for a Hopf point the
    share of those members with the same criticality; ``absent_in`` how often it is missing per fit and
    subset choice (where it is missing); ``artefact`` a note when it exists only because of a jump or a gap of
    a computed polar (:mod:`glidecore.aero.jumps`).
    """

    kind: str
    pitch_deg: float
    alpha_deg: float
    gamma_deg: float
    detail: str
    probability: float
    n: int
    n_ok: int
    pitch_interval_deg: list | None = None
    gamma_interval_deg: list | None = None
    alpha_interval_deg: list | None = None
    criticality_agreement: float | None = None
    absent_in: dict = field(default_factory=dict)
    artefact: str = ""
    n_members: int | None = None  # the ensemble's size, refits that failed included

    @property
    def verdict(self) -> str:
        """'robust' when the point exists in at least :data:`ROBUST` of the ensemble, and at least half of the
        ensemble's refits succeeded (a share of a few survivors earns nothing), else 'uncertain'."""
        enough = self.n_members is None or self.n_ok >= 0.5 * self.n_members
        return "robust" if self.probability >= ROBUST and enough and not self.artefact else "uncertain"

    @property
    def criticality_verdict(self) -> str | None:
        """For a Hopf point: 'confirmed' when >= :data:`ROBUST` of the members that have it agree, else
        'uncertain'; None for a fold."""
        if self.kind != "hopf":
            return None
        ok = self.criticality_agreement is not None and self.criticality_agreement >= ROBUST
        return "confirmed" if ok and self.verdict == "robust" else "uncertain"

    def as_dict(self) -> dict:
        return {"kind": self.kind, "pitch_deg": self.pitch_deg, "alpha_deg": self.alpha_deg,
                "gamma_deg": self.gamma_deg, "detail": self.detail, "probability": self.probability,
                "n": self.n, "n_ok": self.n_ok, "n_members": self.n_members, "pitch_interval_deg": self.pitch_interval_deg,
                "gamma_interval_deg": self.gamma_interval_deg, "alpha_interval_deg": self.alpha_interval_deg,
                "criticality_agreement": self.criticality_agreement, "verdict": self.verdict,
                "criticality_verdict": self.criticality_verdict, "absent_in": self.absent_in,
                "artefact": self.artefact or None}

    def text(self) -> str:
        """One line: probability, interval, criticality."""
        out = f"exists in {100 * self.probability:.0f} % of {self.n_ok} fits"
        if self.pitch_interval_deg is not None:
            out += f", pitch 5-95 % {self.pitch_interval_deg[0]:.2f} to {self.pitch_interval_deg[1]:.2f} deg"
        if self.kind == "hopf" and self.criticality_agreement is not None:
            out += f", {self.detail} in {100 * self.criticality_agreement:.0f} % of them"
        out += f": {self.verdict}"
        if self.artefact:
            out += f" ({self.artefact})"
        return out


@dataclass
class Evidence:
    """Result of :func:`evidence`: one :class:`PointEvidence` per fold and Hopf point of the species' fit."""

    points: list
    members: list = field(repr=False)
    errors: PointErrors
    fits: list
    seed: int = 0
    seconds: float = 0.0
    jumps: list = field(default_factory=list)

    @property
    def n_ok(self) -> int:
        return sum(1 for m in self.members if not m.error)

    def for_feature(self, kind: str, pitch_deg: float) -> PointEvidence | None:
        """The evidence for the point of ``kind`` ('fold' or 'hopf') at ``pitch_deg`` (to 1e-9 deg)."""
        return next((p for p in self.points if p.kind == kind and abs(p.pitch_deg - pitch_deg) < 1e-9), None)

    def warnings(self) -> list[str]:
        out = []
        for p in self.points:
            if p.verdict == "robust" and p.criticality_verdict != "uncertain":
                continue
            name = f"{'fold (' + p.detail + ')' if p.kind == 'fold' else 'Hopf point'} at pitch {p.pitch_deg:.3f} deg"
            if p.artefact:
                out.append(f"{name} {p.artefact}")
            elif p.verdict != "robust":
                where = ", ".join(f"{k} {100 * v:.0f} %" for k, v in sorted(p.absent_in.items(), key=lambda kv: (-kv[1], kv[0]))[:3])
                out.append(f"{name} exists in only {100 * p.probability:.0f} % of the plausible fits of the same "
                           f"data (missing most in: {where}): it may not be in the data")
            else:
                out.append(f"{name}: {p.detail} in {100 * (p.criticality_agreement or 0):.0f} % of the fits that "
                           "have it: criticality uncertain")
        return out

    def as_dict(self) -> dict:
        failed = [m.error for m in self.members if m.error]
        return {"members": len(self.members), "succeeded": self.n_ok, "failed": len(failed),
                "failures": sorted(set(failed))[:5], "seed": self.seed, "seconds": self.seconds,
                "errors": self.errors.as_dict(), "fits": list(self.fits), "robust_at": ROBUST,
                "subsets": sorted({m.subset for m in self.members}),
                "between_sd": BETWEEN_SD, "pitch_window_deg": PITCH_WINDOW_DEG, "alpha_window_deg": ALPHA_WINDOW_DEG, "drop": DROP,
                "points": [p.as_dict() for p in self.points],
                "jumps": [j.as_dict() for j in self.jumps]}


# --- the points of a species and their fits ----------------------------------------------------------------
@dataclass
class _Curves:
    """The points one species is fitted to, as read (before the recipe's cuts and resampling), in degrees."""

    recipe: object  # Recipe
    lift_alpha_deg: np.ndarray
    lift: np.ndarray
    drag_alpha_deg: np.ndarray
    drag: np.ndarray
    rules: tuple  # smoothing rule of each curve: 'auto', 'interpolate' or an absolute s
    range_rad: tuple
    name: str = ""


def _curves_of(species, model, data_dir=None) -> _Curves:
    from ..aero.fitting import Recipe, read_raw, wing_curves

    sp = species
    if sp is not None and getattr(sp, "recipe", None) is not None:
        raw = read_raw(sp.recipe, sp._base(data_dir))
        if getattr(sp.recipe, "wing", None):  # a finite wing: the members are fits of the wing's curves, as the model
            raw = wing_curves(sp.recipe, raw)[0]
        return _Curves(sp.recipe, raw.lift_alpha_deg, raw.lift, raw.drag_alpha_deg, raw.drag,
                       (sp.recipe.smoothing, sp.recipe.smoothing), model.alpha_range, model.name)
    rec = Recipe("table", ("fitted points",), degree=int(model.lift.degree))
    return _Curves(rec, np.rad2deg(model.lift.alpha), np.asarray(model.lift.values, float),
                   np.rad2deg(model.drag.alpha), np.asarray(model.drag.values, float),
                   (float(model.lift.smoothing), float(model.drag.smoothing)), model.alpha_range, model.name)


def fit_choices(degree: int, clean: bool, smoothed: bool) -> list[tuple]:
    """The reasonable fits of one species' points: (name, degree, smoothing factor or 'pchip'/'interpolate').

    ``clean``: the points have no scatter to speak of (:func:`glidecore.aero.errormodel.is_clean`);
    ``smoothed``: the species' own fit smooths (s > 0)."""
    other = 3 if degree == 5 else 5
    out = [("own fit", degree, 1.0), ("quintic" if other == 5 else "cubic", other, 1.0)]
    if smoothed:
        out += [("half the smoothing", degree, 0.5), ("twice the smoothing", degree, 2.0)]
    if clean:
        out += [("monotone (PCHIP)", 3, "pchip")]
        if smoothed or degree != 3:
            out += [("interpolating cubic", 3, "interpolate")]
    return out


def _fit_curve(a_deg, y, degree, rule, factor, n_full, what):
    from scipy.interpolate import PchipInterpolator

    from ..aero.coefficients import SplineFit
    from ..aero.fitting import fit_spline, resolve_smoothing

    a = np.deg2rad(a_deg)
    if factor == "pchip":
        return SplineFit(PchipInterpolator(a, y, extrapolate=True), a, y, 3, 0.0)
    if factor == "interpolate":
        return fit_spline(a_deg, y, 3, "interpolate", what)
    if isinstance(rule, str):
        s = resolve_smoothing(rule, a, y)
    else:
        s = float(rule) * a.size / n_full  # an absolute s bounds a sum over the points: in proportion to them
    s *= factor
    try:
        return fit_spline(a_deg, y, degree, s, what)
    except GlideError:
        if s > 0:  # FITPACK cannot reach so small an s on these points: interpolate, as the 'auto' rule does
            return fit_spline(a_deg, y, degree, 0.0, what)
        raise


def _member_model(curves: _Curves, lift, drag, keep_l, keep_d, choice):
    """The model of one member: the kept (and perturbed) points, the recipe's cuts, the fit ``choice``."""
    from ..aero.coefficients import SplineCoefficients
    from ..aero.fitting import prepare_points
    from ..errors import DataFileError

    name, degree, factor = choice
    rec = curves.recipe
    la, ly = prepare_points(rec, curves.lift_alpha_deg[keep_l], lift[keep_l], "lift")
    da, dy = prepare_points(rec, curves.drag_alpha_deg[keep_d], drag[keep_d], "drag")
    nl = prepare_points(rec, curves.lift_alpha_deg, curves.lift, "lift")[0].size
    nd = prepare_points(rec, curves.drag_alpha_deg, curves.drag, "drag")[0].size
    need = degree + 1
    if la.size < need or da.size < need:
        raise DataFileError("member", f"too few points for a degree-{degree} spline")
    lfit = _fit_curve(la, ly, degree, curves.rules[0], factor, nl, "lift")
    dfit = _fit_curve(da, dy, degree, curves.rules[1], factor, nd, "drag")
    model = SplineCoefficients(lfit, dfit, curves.range_rad[0], curves.range_rad[1], f"{curves.name} ({name})")
    grid = np.linspace(model.alpha_min, model.alpha_max, 2001)
    if np.any(model.cd(grid) <= 0):
        raise DataFileError("member", "fitted drag coefficient is not positive")
    return model


def _subset(n: int, kind: str, rng, parity: int, min_points: int) -> np.ndarray:
    keep = np.ones(n, bool)
    if n <= min_points + 1:
        return keep
    if kind == "thin":
        keep[1:-1] = (np.arange(1, n - 1) % 2) == parity
        if keep.sum() < min_points:
            keep[:] = True
    elif kind == "drop":
        drop = rng.random(n - 2) < DROP
        if not drop.any():
            drop[rng.integers(0, n - 2)] = True
        keep[1:-1] = ~drop
        if keep.sum() < min_points:
            keep[:] = True
    return keep


def _features(diagram) -> list[tuple]:
    """(kind, pitch, alpha, gamma, detail) of every fold and Hopf point (radians)."""
    out = [("fold", f.pitch, f.alpha, f.gamma, f.kind) for f in diagram.folds]
    out += [("hopf", h.pitch, h.alpha, h.gamma, h.criticality) for h in diagram.hopf]
    return out


def match(reference: list, others: list) -> list:
    """For each point of ``reference``, the point of ``others`` that is the same one (or None): same kind (a
    fold of the same kind), within :data:`PITCH_WINDOW_DEG` and :data:`ALPHA_WINDOW_DEG`, one to one, nearest
    pairs first (distance in units of the windows)."""
    pw, aw = math.radians(PITCH_WINDOW_DEG), math.radians(ALPHA_WINDOW_DEG)
    pairs = []
    for i, r in enumerate(reference):
        for j, o in enumerate(others):
            if o[0] != r[0] or (r[0] == "fold" and o[4] != r[4]):
                continue
            dp, da = abs(o[1] - r[1]) / pw, abs(o[2] - r[2]) / aw
            if dp <= 1.0 and da <= 1.0:
                pairs.append((math.hypot(dp, da), i, j))
    out, used = [None] * len(reference), set()
    for _, i, j in sorted(pairs):
        if out[i] is None and j not in used:
            out[i] = others[j]
            used.add(j)
    return out


def _between_points(curves: _Curves, choices):
    """For clean points: the midpoints of each curve's consecutive points, the own fit's and the monotone
    interpolant's values there (what the points do not say about the curve between them), or None
    when the recipe resamples or cuts the points (then the fitted points are not the points read)."""
    rec = curves.recipe
    if rec.resample_deg is not None or rec.keep_deg is not None:
        return None
    out = []
    for a, y, rule in ((curves.lift_alpha_deg, curves.lift, curves.rules[0]),
                       (curves.drag_alpha_deg, curves.drag, curves.rules[1])):
        mid = 0.5 * (a[1:] + a[:-1])
        try:
            own = _fit_curve(a, y, choices[0][1], rule, 1.0, a.size, "points")
            mono = _fit_curve(a, y, 3, rule, "pchip", a.size, "points")
        except GlideError:
            return None
        m = np.deg2rad(mid)
        out.append((mid, own.spline(m), mono.spline(m)))
    return out


def _with_between(curves: _Curves, between, rng):
    """The curves with a midpoint between each two points: at a value between the own fit's and the monotone
    interpolant's (one random weight per member) plus a Gaussian draw of :data:`BETWEEN_SD` times their
    disagreement there."""
    import dataclasses

    arrays = []
    w = float(rng.random())  # the centre: anywhere from the own fit (0) to the monotone interpolant (1)
    for (a, y), (mid, own, mono) in zip(((curves.lift_alpha_deg, curves.lift), (curves.drag_alpha_deg, curves.drag)),
                                        between):
        extra = own + w * (mono - own) + BETWEEN_SD * np.abs(mono - own) * rng.standard_normal(mid.size)
        order = np.argsort(np.r_[a, mid], kind="stable")
        arrays.append((np.r_[a, mid][order], np.r_[y, extra][order]))
    if np.any(arrays[1][1] <= 0):  # a drag midpoint below zero: keep the fit's own value there
        a, y = arrays[1]
        arrays[1] = (a, np.where(y <= 0, np.interp(a, curves.drag_alpha_deg, curves.drag), y))
    use = dataclasses.replace(curves, lift_alpha_deg=arrays[0][0], lift=arrays[0][1], drag_alpha_deg=arrays[1][0],
                              drag=arrays[1][1])
    return use, use.lift, use.drag, np.ones(use.lift.size, bool), np.ones(use.drag.size, bool)


def _run_members(curves: _Curves, errors: PointErrors, choices, n: int, seed: int, clean: bool = False) -> list:
    from ..aero.digitisation import perturb_points
    from ..aero.fitting import RawCurves
    from .bifurcation import critical_points

    rng = np.random.default_rng(seed)
    pert = errors.perturbation()
    nl, nd = curves.lift.size, curves.drag.size
    same = nl == nd and np.array_equal(curves.lift_alpha_deg, curves.drag_alpha_deg)
    between = _between_points(curves, choices) if clean else None
    members = []
    for i in range(n):
        choice = choices[i % len(choices)]
        j = i // len(choices)
        subset = {0: "all points", 4: "every other point"}.get(j % 8, "points left out")
        if between is not None and j % 8 in (1, 2, 5, 6):
            subset = "points between the points"
        kind = {"all points": "all", "every other point": "thin", "points left out": "drop"}.get(subset, "all")
        min_pts = choice[1] + 3
        keep_l = _subset(nl, kind, rng, (j // 8) % 2, min_pts)
        keep_d = keep_l if same else _subset(nd, kind, rng, (j // 8) % 2, min_pts)
        lift, drag = curves.lift, curves.drag
        if pert is not None:
            z = rng.standard_normal(nl + nd)
            raw = RawCurves(curves.lift_alpha_deg, lift, curves.drag_alpha_deg, drag)
            p = perturb_points(raw, z, pert)
            lift, drag = p.lift, p.drag
        use = curves
        if subset == "points between the points":
            use, lift, drag, keep_l, keep_d = _with_between(curves, between, rng)
        m = Member(choice[0], subset)
        try:
            model = _member_model(use, lift, drag, keep_l, keep_d, choice)
            m.points = _features(critical_points(model, n_branch=2))
        except GlideError as exc:
            m.error = str(exc)
        except (ValueError, np.linalg.LinAlgError) as exc:  # a degenerate refit (FITPACK, brentq)
            m.error = f"refit failed: {exc}"
        members.append(m)
    return members


#: confidence with which a reported interval holds the ensemble's 5 % and 95 % quantiles (see :func:`_interval`)
QUANTILE_CONFIDENCE = 0.95


def _interval(values) -> list | None:
    """The 5-95 % interval of ``values``, widened for the ensemble's finite size.

    The ends are the order statistics that lie beyond the ensemble distribution's 5 % and 95 % quantiles with
    probability :data:`QUANTILE_CONFIDENCE` each (distribution-free: the number of members below a quantile
    ``q`` is Binomial(n, q)). The plain sample percentiles of ``n`` members fall inside the quantiles about
    half the time; these ends approach them as ``n`` grows (about the 2.5 % and 97.5 % sample points at
    n = 150). Below n = 59 no order statistic can promise that: the interval is then the members' range,
    beyond each quantile with probability 1 - 0.95**n only. None when fewer than 2 members have the point.
    """
    v = np.sort(np.asarray(values, float))
    n = v.size
    if n < 2:
        return None
    from scipy.stats import binom

    # the j-th smallest (1-based) lies below the 5 % quantile with probability P(Binomial(n, 0.05) >= j)
    j = np.arange(1, n + 1)
    below = binom.sf(j - 1, n, 0.05) >= QUANTILE_CONFIDENCE
    lo = int(j[below][-1]) if below.any() else 1
    return [float(v[lo - 1]), float(v[n - lo])]


def summarise(reference: list, members: list) -> list[PointEvidence]:
    """One :class:`PointEvidence` per reference point from the members' points (see the module docstring)."""
    ok = [m for m in members if not m.error]
    found = [match(reference, m.points) for m in ok]
    out = []
    for i, r in enumerate(reference):
        hits = [(m, f[i]) for m, f in zip(ok, found) if f[i] is not None]
        pe = PointEvidence(r[0], r[1] * DEG, r[2] * DEG, r[3] * DEG, r[4],
                           len(hits) / len(ok) if ok else math.nan, len(hits), len(ok), n_members=len(members))
        if hits:
            pe.pitch_interval_deg = _interval([q[1] * DEG for _, q in hits])
            pe.alpha_interval_deg = _interval([q[2] * DEG for _, q in hits])
            pe.gamma_interval_deg = _interval([q[3] * DEG for _, q in hits])
            if r[0] == "hopf":
                pe.criticality_agreement = float(np.mean([q[4] == r[4] for _, q in hits]))
        absent = {}
        for key in sorted({m.fit for m in ok} | {m.subset for m in ok}):
            group = [f[i] for m, f in zip(ok, found) if key in (m.fit, m.subset)]
            miss = sum(1 for q in group if q is None)
            if miss:
                absent[key] = miss / len(group)
        pe.absent_in = absent
        out.append(pe)
    return out


def point_errors(species, model=None) -> PointErrors:
    """The error model of a species' points: its species file's statement, else the default of its source
    (:meth:`glidecore.species.species.Species.point_errors`); for a bare coefficient model: computed when its
    points are clean, else digitised (2 %)."""
    if species is not None and hasattr(species, "point_errors"):
        return species.point_errors()
    from ..aero.errormodel import is_clean

    if is_clean(model.lift) and is_clean(model.drag):
        return PointErrors("computed", None, "inferred: the points have no scatter (a computed polar)")
    return PointErrors("digitised", 0.02, "inferred: the points scatter (default 2 % of each point's magnitude)")


def evidence(species, diagram=None, n: int = N_MEMBERS, seed: int = 0, data_dir=None,
             errors: PointErrors | None = None) -> Evidence | None:
    """The probability that each fold and Hopf point of a species' fit exists, with intervals.

    Parameters
    ----------
    species : id, Species, path or coefficient model
        Anything :func:`~glidecore.species.coefficients_of` accepts; a Species (or its id or file) brings its
        recipe and its points' error model, a bare model its fitted points.
    diagram : BifurcationDiagram, optional
        The species' :func:`critical_points`, if already computed.
    n : int
        How many refits the ensemble has (at least 8).
    seed : int
        Of the noise and the subsets (the same seed gives the same result).
    errors : PointErrors, optional
        Instead of the species' own error model.

    Returns
    -------
    Evidence or None
        None for models without fitted points (constant coefficients, ...).
    """
    from ..aero.coefficients import SplineCoefficients
    from ..aero.jumps import find_jumps
    from ..species import coefficients_of, get_species
    from .bifurcation import critical_points
    from ..aero.errormodel import is_clean
    from .uncertainty import check_seed

    if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 8):
        raise ParameterError(f"the ensemble needs a whole number of members >= 8, got {n!r}")
    seed = check_seed(seed)
    sp = None
    if not hasattr(species, "alpha_range"):
        sp = get_species(species)
        if sp.recipe is None and sp.kinematics is None:
            return None
        model = sp.coefficients(data_dir)
    else:
        model = coefficients_of(species)
    if not isinstance(model, SplineCoefficients) or not hasattr(model.lift, "values"):
        return None
    diagram = diagram if diagram is not None else critical_points(model)
    errors = errors or point_errors(sp, model)
    t0 = time.perf_counter()
    curves = _curves_of(sp, model, data_dir)
    clean = is_clean(model.lift) and is_clean(model.drag)
    smoothed = model.lift.smoothing > 0 or model.drag.smoothing > 0
    choices = fit_choices(int(model.lift.degree), clean, smoothed)
    members = _run_members(curves, errors, choices, int(n), seed, clean)
    reference = _features(diagram)
    points = summarise(reference, members)
    jumps = []
    if errors.kind == "computed":
        jumps = find_jumps(curves.lift_alpha_deg, curves.lift, curves.drag_alpha_deg, curves.drag)
        if jumps:
            _mark_artefacts(curves, model, choices[0], reference, points, jumps)
    return Evidence(points, members, errors, [c[0] for c in choices], seed, time.perf_counter() - t0, jumps)


def _mark_artefacts(curves, model, own, reference, points, jumps):
    """Mark the points that exist only because of a computed polar's jumps or gaps: refit without the jumps'
    points; a point the refit lacks, or that lies in a gap, is marked with the jumps' angles."""
    from .bifurcation import critical_points

    keep_l = np.ones(curves.lift.size, bool)
    keep_d = np.ones(curves.drag.size, bool)
    for j in jumps:
        if j.kind == "jump":
            al = curves.lift_alpha_deg if j.curve == "lift" else curves.drag_alpha_deg
            k = keep_l if j.curve == "lift" else keep_d
            k[np.isclose(al, j.alpha_deg)] = False
    same = curves.lift.size == curves.drag.size and np.array_equal(curves.lift_alpha_deg, curves.drag_alpha_deg)
    if same:
        keep_l = keep_d = keep_l & keep_d
    try:
        refit = _features(critical_points(_member_model(curves, curves.lift, curves.drag, keep_l, keep_d, own),
                                          n_branch=2))
    except (GlideError, ValueError, np.linalg.LinAlgError):  # as a member's refit: then nothing is marked
        refit = None
    found = match(reference, refit) if refit is not None else [None] * len(reference)
    names = ", ".join(j.text() for j in jumps if j.kind == "jump")
    for r, pe, f in zip(reference, points, found):
        a = r[2] * DEG
        gap = next((j for j in jumps if j.kind == "gap" and j.alpha_deg <= a <= j.alpha_end_deg), None)
        if gap is not None:
            pe.artefact = f"lies in a gap of non-converged points ({gap.text()}): it may be an artefact"
        elif f is None and names and refit is not None:
            pe.artefact = f"exists only because of the jump(s) of the computed polar ({names})"
