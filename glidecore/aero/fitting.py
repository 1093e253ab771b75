"""Fitting recipes: from data files to a :class:`SplineCoefficients` model.

A :class:`Recipe` states exactly how the paper made each species' curves
(the data README, ``glidecore/data/README.md``): which files, which angle cuts, an optional
linear resampling grid, and the spline degree and smoothing factor. Splines
are :class:`scipy.interpolate.UnivariateSpline` fits with alpha in radians,
so that the smoothing factor ``s`` bounds the sum of squared residuals at the
fitted points exactly as in the paper's code.

The smoothing is a number (the paper's absolute ``s``, the built-ins' recipes) or a rule chosen from the
data, the default of users' species files:

``"auto"``
    ``s = n sigma^2``, with sigma the measurement noise of the curve estimated from its own points
    (:func:`noise_sigma`: fourth divided differences, which a smooth curve leaves near zero, and a robust
    spread, which a stall kink does not move). Scattered wind-tunnel or digitised points are smoothed in
    proportion to their scatter; clean computed polars (XFOIL, NeuralFoil) are nearly interpolated, so the
    fit keeps their minimum drag and maximum L/D.
``"interpolate"``
    ``s = 0``: the spline passes through every point.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import UnivariateSpline

from ..errors import DataFileError, ParameterError
from ..io.datafiles import check_angles, read_mat, read_table_csv, read_xy_csv
from .coefficients import SplineCoefficients, SplineFit

#: the smoothing rules a recipe may name instead of an absolute s
SMOOTHING_RULES = ("auto", "interpolate")
LIFT_NAMES = ("cl", "ca", "ca1", "ca2", "c_lift", "lift")
DRAG_NAMES = ("cd", "cw", "cw1", "cw2", "c_drag", "drag")
ALPHA_NAMES = ("alpha_deg", "aoa", "alpha")


@dataclass(frozen=True)
class Recipe:
    """How to turn data files into CL(alpha), CD(alpha).

    Parameters
    ----------
    kind : {'xy', 'table', 'mat', 'polar'}
        'xy': two header-less CSVs ``files = (lift, drag)`` of alpha_deg, value.
        'polar': a solver's polar (XFOIL, XFLR5, a solver CSV: :mod:`glidecore.io.polars`).
        'table': one CSV with a header; columns found by name (alpha_deg/aoa,
        cl/ca*, cd/cw*: German cw is drag, ca is lift).
        'mat': a MATLAB file with ``alpha`` (radians), ``C_lift``, ``C_drag``.
    files : tuple of str
        Paths relative to the data folder (or absolute).
    degree : int
        Spline degree k.
    smoothing : float or {'auto', 'interpolate'}
        Smoothing factor s (sum of squared residuals bound), or a rule that chooses it from each curve's
        points (see the module docstring).
    range_deg : (float, float) or None
        Valid angle-of-attack range in degrees; None means the span of the
        points that are fitted.
    keep_deg : (float, float) or None
        Keep only points with keep_deg[0] <= alpha <= keep_deg[1] before fitting.
    resample_deg : tuple of float or None
        Linearly interpolate the data to these angles before fitting (a
        degree-1 interpolating spline, as in the paper's scripts: where a grid
        angle lies a fraction of a degree past the digitised points, the end
        segment is extended linearly; see :func:`resample_linear`).
    wing : (float, float) or None
        (aspect ratio, Oswald factor e): the points are a section's and the curves fitted are the finite
        wing's, by lifting-line theory (:mod:`glidecore.aero.wing`), before the cuts and the resampling
        (whose angles are the wing's).
    reynolds : float or None
        For a 'polar' file holding several Reynolds numbers (a solver CSV): the one to read.

    Raises
    ------
    ParameterError
        An unknown kind, a degree outside 1-5, a negative or unknown smoothing, a range or cut that is not
        two finite angles lo < hi, a resampling grid that is not increasing, an impossible wing.
    """

    kind: str
    files: tuple
    degree: int = 3
    smoothing: float | str = 1e-4
    range_deg: tuple | None = None
    keep_deg: tuple | None = None
    resample_deg: tuple | None = None
    wing: tuple | None = None
    reynolds: float | None = None

    def __post_init__(self):
        if self.kind not in ("xy", "table", "mat", "polar"):
            raise ParameterError(f"recipe kind must be 'xy', 'table', 'mat' or 'polar', got {self.kind!r}")
        if self.wing is not None:
            from .wing import FiniteWing

            FiniteWing(*self.wing)
        if not (isinstance(self.degree, (int, np.integer)) and 1 <= self.degree <= 5):
            raise ParameterError(f"spline degree must be an integer from 1 to 5, got {self.degree!r}")
        if isinstance(self.smoothing, str):
            if self.smoothing not in SMOOTHING_RULES:
                raise ParameterError(f"smoothing must be a number >= 0 or one of {list(SMOOTHING_RULES)}, got "
                                     f"{self.smoothing!r}")
        elif isinstance(self.smoothing, bool) or not (np.isfinite(self.smoothing) and self.smoothing >= 0):
            raise ParameterError(f"smoothing factor must be finite and >= 0, got {self.smoothing!r}")
        for name in ("range_deg", "keep_deg"):
            v = getattr(self, name)
            if v is not None and not (len(v) == 2 and np.all(np.isfinite(v)) and v[0] < v[1]):
                raise ParameterError(f"{name} must be two finite angles lo < hi in degrees, got {v!r}")
        if self.resample_deg is not None:
            r = np.asarray(self.resample_deg, dtype=float)
            if r.ndim != 1 or r.size < 2 or not np.all(np.isfinite(r)) or np.any(np.diff(r) <= 0):
                raise ParameterError(f"resample_deg must be increasing finite angles, got {self.resample_deg!r}")

    def describe(self) -> dict:
        """Plain-data description of the recipe (for JSON and reports); ``wing`` and ``reynolds`` only when set."""
        out = {
            "kind": self.kind,
            "files": list(self.files),
            "degree": int(self.degree),
            "smoothing": self.smoothing if isinstance(self.smoothing, str) else float(self.smoothing),
            "range_deg": list(self.range_deg) if self.range_deg else None,
            "keep_deg": list(self.keep_deg) if self.keep_deg else None,
            "resample_deg": list(self.resample_deg) if self.resample_deg else None,
        }
        if self.wing is not None:
            from .wing import FiniteWing

            out["wing"] = FiniteWing(*self.wing).describe()
        if self.reynolds is not None:
            out["reynolds"] = float(self.reynolds)
        return out


@dataclass
class RawCurves:
    """Measured points as read from the files (degrees), before cuts and resampling."""

    lift_alpha_deg: np.ndarray
    lift: np.ndarray
    drag_alpha_deg: np.ndarray
    drag: np.ndarray
    paths: list = field(default_factory=list)


def _path(data_dir: Path | None, f) -> Path:
    p = Path(f)
    return p if p.is_absolute() or data_dir is None else data_dir / p


def read_raw(recipe: Recipe, data_dir: Path | None) -> RawCurves:
    """Read the recipe's files and return the measured points in degrees."""
    paths = [_path(data_dir, f) for f in recipe.files]
    if recipe.kind == "xy":
        if len(paths) != 2:
            raise ParameterError(f"an 'xy' recipe needs two files (lift, drag), got {recipe.files!r}")
        al, cl = read_xy_csv(paths[0])
        ad, cd = read_xy_csv(paths[1])
        return RawCurves(al, cl, ad, cd, paths)
    if recipe.kind == "table":
        t = read_table_csv(paths[0], {"alpha_deg": ALPHA_NAMES, "cl": LIFT_NAMES, "cd": DRAG_NAMES})
        return RawCurves(t["alpha_deg"], t["cl"], t["alpha_deg"], t["cd"], paths)
    if recipe.kind == "polar":
        from ..io.polars import polar_member

        pol = polar_member(paths[0], recipe.reynolds)
        return RawCurves(pol.alpha_deg, pol.cl, pol.alpha_deg, pol.cd, paths)
    m = read_mat(paths[0], ("alpha", "C_lift", "C_drag"))
    a = np.rad2deg(m["alpha"])
    check_angles(paths[0], a)
    return RawCurves(a, m["C_lift"], a, m["C_drag"], paths)


def wing_curves(recipe: Recipe, raw: RawCurves) -> tuple[RawCurves, dict]:
    """The finite wing's points from a section's (``recipe.wing``; :meth:`glidecore.aero.wing.FiniteWing.transform`)
    and what is valid; lift and drag must be given at the same angles."""
    from .wing import FiniteWing

    if raw.lift_alpha_deg.shape != raw.drag_alpha_deg.shape or np.any(raw.lift_alpha_deg != raw.drag_alpha_deg):
        raise DataFileError(raw.paths[-1], "[wing] needs the lift and the drag at the same angles (a table, .mat or "
                                           "polar file): the induced drag of each point needs its lift")
    a, cl, cd, info = FiniteWing(*recipe.wing).transform(raw.lift_alpha_deg, raw.lift, raw.drag, raw.paths[0])
    return RawCurves(a, cl, a, cd, raw.paths), info


def resample_linear(grid, alpha, values) -> np.ndarray:
    """Piecewise-linear interpolation of (alpha, values) at ``grid``, end segments extended linearly.

    This is the degree-1 interpolating spline of the paper's scripts: inside
    the data it is ``np.interp``; a grid angle past the first (last) point
    lies on the line through the first (last) two points.
    """
    g = np.asarray(grid, float)
    a, y = np.asarray(alpha, float), np.asarray(values, float)
    out = np.interp(g, a, y)
    lo, hi = g < a[0], g > a[-1]
    out[lo] = y[0] + (g[lo] - a[0]) * (y[1] - y[0]) / (a[1] - a[0])
    out[hi] = y[-1] + (g[hi] - a[-1]) * (y[-1] - y[-2]) / (a[-1] - a[-2])
    return out


def prepare_points(recipe: Recipe, alpha_deg, values, path) -> tuple[np.ndarray, np.ndarray]:
    """Apply the recipe's cut and resampling to one curve; returns (alpha_deg, values)."""
    a, y = np.asarray(alpha_deg, float), np.asarray(values, float)
    if recipe.keep_deg is not None:
        keep = (a >= recipe.keep_deg[0]) & (a <= recipe.keep_deg[1])
        a, y = a[keep], y[keep]
    if recipe.resample_deg is not None:
        grid = np.asarray(recipe.resample_deg, float)
        if a.size < 2:
            raise DataFileError(path, f"only {a.size} point(s) to interpolate from; need at least 2")
        y = resample_linear(grid, a, y)
        a = grid
    need = recipe.degree + 1
    if a.size < need:
        raise DataFileError(
            path, f"{a.size} points after the recipe's cuts, fewer than the {need} a degree-{recipe.degree} spline needs"
        )
    return a, y


def noise_sigma(alpha, values, order: int = 4) -> float:
    """Standard deviation of the measurement noise of one curve, estimated from its points alone.

    Every ``order + 1`` consecutive points give one divided difference of order ``order``, scaled to unit
    norm: it annihilates polynomials of degree < ``order`` (so a smooth curve gives nearly zero) and has
    variance sigma^2 for independent noise of variance sigma^2, whatever the spacing of the angles. sigma
    is 1.4826 times the median absolute value of these differences (robust: a stall kink or an outlier
    moves a few of them, not the median). Fewer than ``order + 3`` points: 0.

    Parameters
    ----------
    alpha, values : array_like
        The points (angles in any unit, strictly increasing).
    """
    a, y = np.asarray(alpha, float), np.asarray(values, float)
    m = a.size - order
    if m < 3:
        return 0.0
    windows = np.lib.stride_tricks.sliding_window_view(a, order + 1)
    ys = np.lib.stride_tricks.sliding_window_view(y, order + 1)
    diff = windows[:, :, None] - windows[:, None, :]
    np.einsum("ijj->ij", diff)[:] = 1.0
    c = 1.0 / np.prod(diff, axis=2)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    d = np.sum(c * ys, axis=1)
    return float(1.4826 * np.median(np.abs(d)))


def resolve_smoothing(smoothing, alpha, values) -> float:
    """The absolute smoothing factor s of one curve: a number as it is, ``'interpolate'`` 0, ``'auto'``
    n sigma^2 with sigma from :func:`noise_sigma`."""
    if smoothing == "interpolate":
        return 0.0
    if smoothing == "auto":
        sigma = noise_sigma(alpha, values)
        # noise at rounding level (exact or computed curves): interpolate, as FITPACK cannot meet a tiny s
        return 0.0 if sigma <= 1e-9 * float(np.ptp(values)) else float(np.size(values) * sigma ** 2)
    return float(smoothing)


def fit_spline(alpha_deg, values, degree: int, smoothing, path) -> SplineFit:
    """Fit ``UnivariateSpline(alpha_rad, values, k=degree, s=s)``, with s = ``smoothing`` or the value its
    rule gives (:func:`resolve_smoothing`)."""
    a = np.deg2rad(np.asarray(alpha_deg, float))
    y = np.asarray(values, float)
    s = resolve_smoothing(smoothing, a, y)

    def fit(s):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return UnivariateSpline(a, y, k=int(degree), s=s)

    try:
        spl = fit(s)
    except Exception as exc:
        if smoothing != "auto" or s == 0.0:
            raise DataFileError(path, f"spline fit (k={degree}, s={s:.3g}) failed: {exc}") from None
        try:  # FITPACK cannot reach so small an s on these points: they are that clean, so interpolate
            s = 0.0
            spl = fit(s)
        except Exception as exc2:
            raise DataFileError(path, f"spline fit (k={degree}, s=0) failed: {exc2}") from None
    return SplineFit(spl, a, y, int(degree), s)


def build_model(recipe: Recipe, data_dir: Path | None, name: str = "") -> SplineCoefficients:
    """Read, cut, resample and fit: the species' coefficient model."""
    return model_from_raw(recipe, read_raw(recipe, data_dir), name)


def model_from_raw(recipe: Recipe, raw: RawCurves, name: str = "") -> SplineCoefficients:
    """Cut, resample and fit measured points (e.g. perturbed ones, :mod:`glidecore.analysis.uncertainty`)."""
    lp = raw.paths[0]
    dp = raw.paths[-1]
    if recipe.wing is not None:
        raw = wing_curves(recipe, raw)[0]
    la, ly = prepare_points(recipe, raw.lift_alpha_deg, raw.lift, lp)
    da, dy = prepare_points(recipe, raw.drag_alpha_deg, raw.drag, dp)
    lift = fit_spline(la, ly, recipe.degree, recipe.smoothing, lp)
    drag = fit_spline(da, dy, recipe.degree, recipe.smoothing, dp)
    if recipe.range_deg is not None:
        lo, hi = recipe.range_deg
    else:
        lo, hi = max(la[0], da[0]), min(la[-1], da[-1])
    model = SplineCoefficients(lift, drag, float(np.deg2rad(lo)), float(np.deg2rad(hi)), name)
    grid = np.linspace(model.alpha_min, model.alpha_max, 2001)
    if np.any(model.cd(grid) <= 0):
        bad = np.rad2deg(grid[np.argmax(model.cd(grid) <= 0)])
        raise DataFileError(dp, f"fitted drag coefficient is not positive at alpha = {bad:.3g} deg; check the drag data")
    return model
