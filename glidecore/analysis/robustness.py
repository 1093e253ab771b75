"""Robustness of the bifurcation structure to the choice of fit (issue 18).

A fold or a Hopf point of a fitted species is a property of its data only if another reasonable fit of
the same points has it too. :func:`robustness` refits the points of a spline model two ways and locates
the folds and Hopf points of each (:func:`~glidecore.analysis.bifurcation.critical_points`):

``monotone``
    the shape-preserving piecewise-cubic (PCHIP) interpolant of the points: no overshoot, so no ringing
    after a sharp stall. A fold the spline has and this interpolant lacks may be the spline's ringing.
    Made only for clean points (computed polars, fine measurements: the noise of each curve,
    :func:`~glidecore.aero.fitting.noise_sigma`, below :data:`CLEAN_NOISE` of its range); an interpolant of
    scattered points has the scatter's folds, and there the digitisation check says what survives noise.
``quintic``
    a degree-5 spline with the same smoothing rule: its third derivative is continuous, which the first
    Lyapunov coefficient (SI eq 6.39) needs; a cubic spline's third derivative is piecewise constant, so
    a cubic fit's sub- or supercriticality can depend on where its knots fall.

A feature *survives* an alternative when the alternative has one of the same kind (fold of the same
kind, or Hopf point) within :data:`PITCH_TOLERANCE_DEG` in pitch and :data:`ALPHA_TOLERANCE_DEG` in angle of
attack; the pitch shift to the nearest feature of the same kind within the angle tolerance is reported
either way (a feature that is there but moved). Each feature gets a verdict: ``robust`` (it survives both), or ``fit-dependent``; each Hopf point a
criticality verdict: ``confirmed`` when the quintic fit gives the same criticality, ``uncertain`` when it
does not or has no such Hopf point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..aero.coefficients import SplineCoefficients, SplineFit
from ..aero.errormodel import CLEAN_NOISE, is_clean  # noqa: F401  (defined here until issue 29)
from ..aero.fitting import fit_spline
from ..species import coefficients_of

PITCH_TOLERANCE_DEG = 0.5
ALPHA_TOLERANCE_DEG = 3.0


@dataclass
class FeatureVerdict:
    """One fold or Hopf point of the species' fit and whether the alternative fits have it (degrees).

    ``kind`` is 'fold' or 'hopf'; ``detail`` the fold's kind ('max pitch'/'min pitch') or the Hopf point's
    criticality; ``in_monotone``/``in_quintic`` whether each alternative has it (None: the alternative could
    not be made); ``criticality_quintic`` the quintic fit's criticality of the matching Hopf point.
    """

    kind: str
    pitch_deg: float
    alpha_deg: float
    detail: str
    in_monotone: bool | None
    in_quintic: bool | None
    criticality_quintic: str | None = None
    shift_monotone_deg: float | None = None
    shift_quintic_deg: float | None = None

    @property
    def verdict(self) -> str:
        """'robust' if every alternative that could be made has the feature, else 'fit-dependent'."""
        return "fit-dependent" if False in (self.in_monotone, self.in_quintic) else "robust"

    @property
    def criticality_verdict(self) -> str | None:
        """For a Hopf point: 'confirmed' (the quintic fit agrees) or 'uncertain'; None for a fold."""
        if self.kind != "hopf":
            return None
        return "confirmed" if self.criticality_quintic == self.detail else "uncertain"

    def as_dict(self) -> dict:
        return {"kind": self.kind, "pitch_deg": self.pitch_deg, "alpha_deg": self.alpha_deg, "detail": self.detail,
                "in_monotone": self.in_monotone, "in_quintic": self.in_quintic,
                "criticality_quintic": self.criticality_quintic, "shift_monotone_deg": self.shift_monotone_deg,
                "shift_quintic_deg": self.shift_quintic_deg, "verdict": self.verdict,
                "criticality_verdict": self.criticality_verdict}


@dataclass
class Robustness:
    """Result of :func:`robustness`: a verdict per feature, the monotone interpolant's features that the fit
    lacks, and one warning per doubtful feature."""

    features: list[FeatureVerdict]
    only_in_monotone: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def for_feature(self, kind: str, pitch_deg: float) -> FeatureVerdict | None:
        """The verdict of the feature of ``kind`` at ``pitch_deg`` (to 1e-9 deg)."""
        return next((f for f in self.features if f.kind == kind and abs(f.pitch_deg - pitch_deg) < 1e-9), None)

    def as_dict(self) -> dict:
        return {"features": [f.as_dict() for f in self.features], "only_in_monotone": self.only_in_monotone,
                "warnings": list(self.warnings), "pitch_tolerance_deg": PITCH_TOLERANCE_DEG,
                "alpha_tolerance_deg": ALPHA_TOLERANCE_DEG}


def _refit(model: SplineCoefficients, make) -> SplineCoefficients | None:
    try:
        lift, drag = make(model.lift), make(model.drag)
    except Exception:  # noqa: BLE001  too few points for this alternative, a failing fit: no such alternative
        return None
    alt = SplineCoefficients(lift, drag, model.alpha_min, model.alpha_max, model.name)
    grid = np.linspace(model.alpha_min, model.alpha_max, 2001)
    return alt if np.all(alt.cd(grid) > 0) else None


def alternative_models(model: SplineCoefficients) -> dict:
    """The monotone (PCHIP) and quintic refits of the points of ``model`` (None where one cannot be made, or
    the monotone one for scattered points)."""
    def monotone(fit: SplineFit) -> SplineFit:
        return SplineFit(PchipInterpolator(fit.alpha, fit.values, extrapolate=True), fit.alpha, fit.values, 3, 0.0)

    def quintic(fit: SplineFit) -> SplineFit:
        return fit_spline(np.rad2deg(fit.alpha), fit.values, 5, fit.smoothing, "quintic refit")

    clean = is_clean(model.lift) and is_clean(model.drag)
    return {"monotone": _refit(model, monotone) if clean else None, "quintic": _refit(model, quintic)}


def _features(diagram) -> list[tuple]:
    out = [("fold", math.degrees(f.pitch), math.degrees(f.alpha), f.kind) for f in diagram.folds]
    out += [("hopf", math.degrees(h.pitch), math.degrees(h.alpha), h.criticality) for h in diagram.hopf]
    return out


def _nearest(feature, others):
    """The feature of ``others`` of the same kind nearest in pitch within the angle-of-attack tolerance."""
    kind, pitch, alpha, detail = feature
    best = None
    for o in others:
        if o[0] != kind or (kind == "fold" and o[3] != detail) or abs(o[2] - alpha) > ALPHA_TOLERANCE_DEG:
            continue
        if best is None or abs(o[1] - pitch) < abs(best[1] - pitch):
            best = o
    return best


def _match(feature, others):
    best = _nearest(feature, others)
    return best if best is not None and abs(best[1] - feature[1]) <= PITCH_TOLERANCE_DEG else None


def robustness(species, diagram=None) -> Robustness | None:
    """Verdicts on the folds and Hopf points of a fitted species (see the module docstring).

    Parameters
    ----------
    species : id, Species, path or coefficient model
        Anything :func:`~glidecore.species.coefficients_of` accepts.
    diagram : BifurcationDiagram, optional
        The species' :func:`critical_points`, if already computed.

    Returns
    -------
    Robustness or None
        None for models without fitted points (constant coefficients).
    """
    from .bifurcation import critical_points

    model = coefficients_of(species)
    if not isinstance(model, SplineCoefficients) or not hasattr(model.lift, "values"):
        return None
    diagram = diagram if diagram is not None else critical_points(model)
    own = _features(diagram)
    alts = {k: (None if m is None else _features(critical_points(m))) for k, m in alternative_models(model).items()}
    verdicts = []
    for f in own:
        found = {k: None if feats is None else _match(f, feats) for k, feats in alts.items()}
        near = {k: None if feats is None else _nearest(f, feats) for k, feats in alts.items()}
        shift = {k: None if n is None else n[1] - f[1] for k, n in near.items()}
        verdicts.append(FeatureVerdict(
            f[0], f[1], f[2], f[3],
            None if alts["monotone"] is None else found["monotone"] is not None,
            None if alts["quintic"] is None else found["quintic"] is not None,
            found["quintic"][3] if f[0] == "hopf" and found["quintic"] is not None else None,
            shift["monotone"], shift["quintic"]))
    extra = []
    for o in alts["monotone"] or []:
        if _match(o, own) is None:
            extra.append({"kind": o[0], "pitch_deg": o[1], "alpha_deg": o[2], "detail": o[3]})
    warnings = []
    for v in verdicts:
        name = f"{'fold (' + v.detail + ')' if v.kind == 'fold' else 'Hopf point'} at pitch {v.pitch_deg:.3f} deg"
        if v.in_monotone is False:
            warnings.append(f"{name} is not in the monotone interpolant of the same points: it may come from the "
                            "spline's ringing, not from the data")
        elif v.in_quintic is False:
            where = ("has none" if v.shift_quintic_deg is None
                     else f"has it {v.shift_quintic_deg:+.2f} deg away in pitch")
            warnings.append(f"{name}: the quintic refit of the same points {where}")
        if v.criticality_verdict == "uncertain":
            other = v.criticality_quintic or "no such Hopf point"
            warnings.append(f"{name}: {v.detail} in this fit, {other} in the quintic refit: criticality uncertain")
    return Robustness(verdicts, extra, warnings)
