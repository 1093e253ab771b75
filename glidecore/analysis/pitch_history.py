"""Pitch histories of filmed glides: which pitch theta(t) makes the model fly a measured glide, and how much
control that is (issue 23; the question the paper's conclusion leaves open, section 5 and SI section 4).

The kinematic squirrel's coefficients were made by assuming pitch 0 throughout every filmed glide (SI
section 4). Here the assumption is turned around: given a coefficient model (by default that pooled fit,
``kinematic_squirrel``; any species may be given), find the pitch history theta(t) with which the model
of eq 2.3-2.4 (physical units, eq 2.5-2.6 rescaled) reproduces a sampled trajectory t, x, z.

Units: SI at the edges of this module (s, m, m/s, kg, m^2) and radians inside; every ``as_dict`` and CSV
column gives angles in degrees (keys ending in ``_deg``). The equations of motion are those of
:class:`glidecore.runtime.system.GlideSystem` (eq 2.3-2.4 with k = rho S / (2 m) = eps / c, eq 2.4 of the
non-dimensional section); nothing here restates them.

Method
------
0. *Kinematics* (SI section 4): velocities and accelerations by 81-point moving-window lines
   (:func:`glidecore.aero.differentiation.moving_window_slope`), CL and CD from the force balance (SI
   section 4, the rearranged eq 2.1-2.2), which does not involve pitch at all, glide angle
   gamma = -atan2(vz, vx).
1. *Pointwise* (:func:`pointwise_pitch`): at each sample the angle of attack alpha in the model's data
   range whose (CL(alpha), CD(alpha)) is nearest to the measured (CL, CD) in the Mahalanobis metric of
   their covariance (the film's position noise propagated through the moving-window fits and the force
   balance, linearised); theta = alpha - gamma (eq 2.2's alpha = gamma + theta); the distance left over is
   the residual: what pitch alone cannot explain.
2. *Trajectory fit* (:func:`pitch_history`): theta(t) a clamped cubic B-spline with knots every
   :data:`KNOT_SPACING_S` seconds, started from a least-squares spline through step 1, fitted with
   ``scipy.optimize.least_squares`` (trust-region reflective) so that the model driven by it reproduces the
   film's positions: residuals x_model - x_film and z_model - z_film, each divided by the film's noise at that
   sample (white: the least squares and Mallows' Cp are exact; ``data='velocity'`` fits the moving window's
   velocities W x, W z instead, the method before issue 29, whose correlated noise made the roughness choice
   erratic). A roughness penalty lam * integral of theta''(t)^2 dt smooths it; lam is chosen among
   :data:`LAMBDAS` by Mallows' Cp (the largest weight within :data:`CP_TOLERANCE` of the smallest), the noise
   scaled up to what the most flexible fit leaves over; when that residual is structured (the model cannot fly
   the glide within the noise) by the criterion of
   :func:`glidecore.analysis.pitch_calibration.structured_cp`, which does not chase a misfit into oscillation.
   The launch state comes from the film (a cubic fit to its first window) and is refined with the pitch
   (``launch='fit'``, within :data:`LAUNCH_POSITION_TOLERANCE` and :data:`LAUNCH_TOLERANCE`; ``'film'`` keeps
   it). A one-sided penalty keeps the angle of attack :data:`ALPHA_MARGIN` inside the data range, so the fitted
   glide never needs the coefficients beyond their data. The glide is integrated by RK4 (2 steps per sample) on
   the system's scalar path; the Jacobian is the exact derivative of that discrete glide (forward sensitivities
   from GlideSystem.linearization: f, d f/d(vx, vz), d f/d theta).

Outputs: theta(t) with a 95 % band (:mod:`glidecore.analysis.pitch_calibration`: a parametric bootstrap of the
film's noise through the whole fit, the roughness choice included, with a model-discrepancy term when the
residuals are structured; its coverage on glides of known pitch is tests/test_pitch_history_coverage.py), the
verdict whether the model can fly the glide at all (:class:`~glidecore.analysis.pitch_calibration.FitCheck`),
the reproduced trajectory against the film (RMS of x, z, vx, vz) beside pitch 0 and the best constant pitch
(fitted the same way, launch included), the control effort (pitch range, integral of |d theta/dt|, time beyond
the folds and Hopf points of the model's bifurcation diagram around the pitch the glide flies), and the
fraction of the pitch-0 model's velocity error that the history removes (n/a when pitch 0 fits within the
noise). :func:`drive_fmu` runs the glide FMU in fmpy with the history as its pitch input table and compares it
with the library's trajectory.

Outside the data range the comparisons (pitch 0, constant pitch) hold CL and CD at the nearest end of the
range, as the FMUs do (:class:`ClampedCoefficients`); the time they spend there is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from math import comb

import numpy as np

from ..aero.coefficients import CoefficientModel
from ..aero.differentiation import moving_window_slope
from ..aero.kinematics import KinematicsRecipe, force_coefficients
from ..checks import positive
from ..errors import ParameterError
from ..io.limits import check_size
from ..scaling import RHO_AIR, G, Scales
from ..species import coefficients_of, species_name
from .. import kernels
from ..runtime.system import GlideSystem, glide_angle
from ..runtime.tables import CoefficientTables
from .pitch_calibration import (RESAMPLES, BootstrapBand, Discrepancy, FitCheck, bootstrap_band, coefficient_distance,
                                discrepancy, fit_check, structured_cp)

DEG = 180.0 / math.pi
#: spacing of the pitch spline's knots (s): 8 knots per second resolve pitch oscillations of 2 Hz (issue 29: at
#: 0.25 s a 2 Hz sine of 3 deg came back with an RMS error of 2 deg); the roughness penalty keeps slower
#: histories as smooth as the data ask
KNOT_SPACING_S = 0.125
#: the spline's degree (cubic: continuous pitch rate and acceleration)
DEGREE = 3
#: the moving window of the kinematics (SI section 4): 81 samples, 0.64 s at 125 Hz
WINDOW = KinematicsRecipe().window
#: the fitted angle of attack stays this far inside the data range (rad)
ALPHA_MARGIN = math.radians(0.05)
#: weight of the data-range penalty: m/s of velocity residual per rad beyond the margin
RANGE_WEIGHT = 200.0
#: bound on the spline coefficients (rad): the pitch stays within it (convex hull of a B-spline)
PITCH_BOUND = math.radians(75.0)
#: order of the differences that estimate the position noise (white noise: var(diff^q) = C(2q, q) sigma^2)
DIFF_ORDER = 4
#: samples over which the local noise level is averaged
NOISE_WINDOW = 41
#: smallest position noise assumed (m): keeps the metric of step 1 finite for noise-free synthetic data
NOISE_FLOOR = 1e-6
#: limits of one fit (samples of the trajectory; coefficients of the pitch spline)
MAX_SAMPLES = 10_000
MAX_COEFFICIENTS = 400
#: memory and time of a fit per sample (measured here: 3.4 GB for 50,000 samples before the fit; 44 s for 2,000)
BYTES_PER_SAMPLE = 70_000.0
SECONDS_PER_SAMPLE = 0.02
#: confidence level of the pitch band
BAND_Z = 1.959963984540054
#: default species: the pooled fit of the filmed glides
DEFAULT_SPECIES = "kinematic_squirrel"
#: quantile of the film noise's own residual sum of squares below which pitch 0 "fits within the noise"
ZERO_FITS_QUANTILE = 0.99


# --- trajectories ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trajectory:
    """A sampled glide: times and positions, and the animal's size.

    Attributes
    ----------
    t : ndarray
        Sample times (s), strictly increasing.
    x, z : ndarray
        Horizontal distance and height (m, z up), any origin.
    mass, area, chord : float
        kg, m^2 (projected area S), m (chord c).
    rho, g : float
        Air density (kg/m^3) and gravity (m/s^2).
    label : str
        How the glide is named in messages and outputs.
    trial : int or None
        The number of a built-in filmed trial.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    mass: float
    area: float
    chord: float
    rho: float = RHO_AIR
    g: float = G
    label: str = ""
    trial: int | None = None

    def __post_init__(self):
        for name, unit in (("mass", "kg"), ("area", "m^2"), ("chord", "m"), ("rho", "kg/m^3"), ("g", "m/s^2")):
            object.__setattr__(self, name, positive(name, getattr(self, name), unit))
        arrs = []
        for name in ("t", "x", "z"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim != 1:
                raise ParameterError(f"{self.label or 'trajectory'}: {name} must be one-dimensional")
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"{self.label or 'trajectory'}: {name} has a value that is not finite "
                                     f"(sample {int(np.flatnonzero(~np.isfinite(a))[0]) + 1})")
            object.__setattr__(self, name, a)
            arrs.append(a)
        if not arrs[0].size == arrs[1].size == arrs[2].size:
            raise ParameterError(f"{self.label or 'trajectory'}: t, x and z differ in length "
                                 f"({arrs[0].size}, {arrs[1].size}, {arrs[2].size})")
        d = np.diff(arrs[0])
        if np.any(d <= 0):
            i = int(np.flatnonzero(d <= 0)[0])
            raise ParameterError(f"{self.label or 'trajectory'}: times must increase strictly; sample {i + 2} is "
                                 f"not later than sample {i + 1}")

    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.t[-1] - self.t[0])

    def scales(self) -> Scales:
        """Unit conversions of this animal: eps = rho c S / (2 m) (eq 2.4 of section 2.2)."""
        return Scales.from_mass_area(self.mass, self.chord, self.area, self.rho, self.g)


def trial_trajectory(number: int, data_dir=None, recipe: KinematicsRecipe = KinematicsRecipe()) -> Trajectory:
    """One filmed squirrel glide (Bahlman et al. 2013, 125 Hz) with the kinematics recipe's average squirrel
    (m = 0.0927 kg, S = 0.0154 m^2, c = 0.169 m, rho = 1.204 kg/m^3)."""
    from ..aero.kinematics import analyse

    res = analyse(data_dir, recipe)
    chosen = {k.number: k for k in res.trials}
    if number in chosen:
        k = chosen[number]
    else:
        k = analyse(data_dir, recipe, trials=[int(number)]).trial(int(number))
    return Trajectory(k.t, k.x, k.z, recipe.mass, recipe.area, recipe.chord, recipe.rho, recipe.g,
                      f"trial {number}", int(number))


def selected_trials(data_dir=None, recipe: KinematicsRecipe = KinematicsRecipe()) -> list[int]:
    """The numbers of the 15 trials that pass the selection of SI section 4 (the pooled fit's trials)."""
    from ..aero.kinematics import analyse

    return [k.number for k in analyse(data_dir, recipe).trials]


# --- the film's noise -----------------------------------------------------------------------------------------
def difference_noise(y, order: int = DIFF_ORDER) -> np.ndarray:
    """diff^q(y) / sqrt(C(2q, q)): for white noise of standard deviation sigma each value has variance sigma^2,
    while a smooth signal sampled finely contributes almost nothing (its q-th differences are O(dt^q))."""
    return np.diff(np.asarray(y, float), order) / math.sqrt(comb(2 * order, order))


def local_noise(y, order: int = DIFF_ORDER, window: int = NOISE_WINDOW, floor: float = NOISE_FLOOR) -> np.ndarray:
    """Per-sample position noise (same units as ``y``): the RMS of :func:`difference_noise` over ``window``
    samples around each sample (the film's noise grows along a glide; the paper notes it, SI section 4)."""
    d2 = difference_noise(y, order) ** 2
    n = len(y)
    k = np.ones(min(window, d2.size))
    num = np.convolve(d2, k, mode="same")
    cnt = np.convolve(np.ones_like(d2), k, mode="same")
    local = np.sqrt(num / cnt)
    # the q-th difference k spans samples k .. k + q: centre it
    pos = np.arange(d2.size) + order / 2.0
    out = np.interp(np.arange(n), pos, local)
    return np.maximum(out, floor)


@dataclass(frozen=True)
class NoiseProfile:
    """Position noise of the film as a straight line over the glide: sigma(s) = a + b s with s = 0 at the first
    and 1 at the last sample (m), separately for x and z, fitted to the pooled difference estimates of the
    15 trials (SI section 4 notes that digitisation errors grow along the glide)."""

    x: tuple[float, float]
    z: tuple[float, float]
    rms_x: float
    rms_z: float
    trials: tuple = ()

    def sigma(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(sigma_x, sigma_z) in m at glide fractions ``s`` in [0, 1]."""
        s = np.clip(np.asarray(s, float), 0.0, 1.0)
        return (np.maximum(self.x[0] + self.x[1] * s, 0.0), np.maximum(self.z[0] + self.z[1] * s, 0.0))

    def as_dict(self) -> dict:
        return {"sigma_x_m": {"start": self.x[0], "end": self.x[0] + self.x[1]},
                "sigma_z_m": {"start": self.z[0], "end": self.z[0] + self.z[1]},
                "rms_x_m": self.rms_x, "rms_z_m": self.rms_z, "trials": list(self.trials),
                "method": f"RMS of the order-{DIFF_ORDER} differences / sqrt(C({2 * DIFF_ORDER}, {DIFF_ORDER})) in "
                          "10 bins of the glide fraction, pooled over the trials, and a straight line through them"}


def film_noise(data_dir=None, trials: list[int] | None = None, bins: int = 10) -> NoiseProfile:
    """The position noise of the filmed trials (default: the 15 selected), from their residuals about a smooth
    path (the order-4 differences): a :class:`NoiseProfile`."""
    numbers = selected_trials(data_dir) if trials is None else list(trials)
    sx, sz, frac = [], [], []
    for num in numbers:
        tr = trial_trajectory(num, data_dir)
        dx, dz = difference_noise(tr.x), difference_noise(tr.z)
        s = (np.arange(dx.size) + DIFF_ORDER / 2.0) / (tr.n - 1)
        sx.append(dx)
        sz.append(dz)
        frac.append(s)
    sx, sz, frac = (np.concatenate(a) for a in (sx, sz, frac))
    edges = np.linspace(0.0, 1.0, bins + 1)
    centre, rx, rz = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (frac >= lo) & (frac < hi) if hi < 1 else (frac >= lo)
        if m.sum() > 5:
            centre.append(frac[m].mean())
            rx.append(np.sqrt(np.mean(sx[m] ** 2)))
            rz.append(np.sqrt(np.mean(sz[m] ** 2)))
    bx = np.polyfit(centre, rx, 1)
    bz = np.polyfit(centre, rz, 1)
    return NoiseProfile((float(bx[1]), float(bx[0])), (float(bz[1]), float(bz[0])),
                        float(np.sqrt(np.mean(sx ** 2))), float(np.sqrt(np.mean(sz ** 2))), tuple(numbers))


# --- the moving-window operator -------------------------------------------------------------------------------
def window_matrix(t, window: int = WINDOW):
    """The moving-window slope as a sparse matrix W (n x n): ``W @ y == moving_window_slope(t, y, window)``.

    Row i holds the least-squares line's weights (t_j - mean t) / sum (t_j - mean t)^2 over the window of
    sample i (centred, growing from the half-window at the ends; SI section 4)."""
    from scipy import sparse

    t = np.asarray(t, float)
    n = t.size
    if n < window:
        raise ParameterError(f"{n} samples are fewer than the moving window of {window}")
    h = (window - 1) // 2
    rows, cols, vals = [], [], []
    for i in range(n):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        tw = t[lo:hi] - t[lo:hi].mean()
        rows.append(np.full(hi - lo, i))
        cols.append(np.arange(lo, hi))
        vals.append(tw / np.dot(tw, tw))
    return sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


# --- coefficients held at the ends of their range -------------------------------------------------------------
class ClampedCoefficients(CoefficientModel):
    """A coefficient model with CL and CD held at the nearest end of the data range outside it (zero slopes
    there), as the glide FMUs do: defined at every angle, equal to ``model`` inside its range."""

    def __init__(self, model: CoefficientModel):
        self.model = model
        self.lo, self.hi = (float(a) for a in model.alpha_range)
        self.name = f"{model.name or 'coefficients'} (held at the ends of the data range)"
        self.alpha_min, self.alpha_max = -np.inf, np.inf

    def _prepare(self, alpha, outside: str):
        a = np.asarray(alpha, dtype=float)
        return a, np.zeros(a.shape, bool)  # defined everywhere: 'hold' is what it does with any ``outside``

    def _eval(self, a, nu):
        c = np.clip(a, self.lo, self.hi)
        if nu == 0:
            return self.model.clcd(c, outside="extend")
        cl, cd = self.model.derivatives(c, order=nu, outside="extend")
        inside = (a >= self.lo) & (a <= self.hi)
        return np.where(inside, cl[nu], 0.0), np.where(inside, cd[nu], 0.0)


# --- kinematics and step 1 ------------------------------------------------------------------------------------
@dataclass
class FilmKinematics:
    """The film's derived quantities at every sample (SI section 4), SI units, angles in rad.

    ``sigma_x``, ``sigma_z``: per-sample position noise (m); ``cov``: (n, 2, 2) covariance of (CL, CD) from it.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    ax: np.ndarray
    az: np.ndarray
    gamma: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    sigma_x: np.ndarray
    sigma_z: np.ndarray
    cov: np.ndarray
    W: object = field(repr=False)


def film_kinematics(traj: Trajectory, window: int = WINDOW) -> FilmKinematics:
    """Velocities, accelerations, glide angle and CL, CD of a trajectory (pitch-free force balance of SI
    section 4), with the covariance of (CL, CD) from the local position noise propagated (linearised)
    through the two moving-window fits and the force balance."""
    if traj.n < window:
        raise ParameterError(f"{traj.label or 'trajectory'}: {traj.n} samples are fewer than the moving window "
                             f"of {window} the kinematics need")
    check_size(f"{traj.label or 'trajectory'}: samples", traj.n, MAX_SAMPLES, how=None)
    t = traj.t
    W = window_matrix(t, window)
    pos = np.column_stack([traj.x, traj.z])
    vel = moving_window_slope(t, pos, window)
    acc = moving_window_slope(t, vel, window)
    vx, vz, ax, az = vel[:, 0], vel[:, 1], acc[:, 0], acc[:, 1]
    try:
        cl, cd, gam, _ = force_coefficients(vx, vz, ax, az, 0.0, traj.mass, traj.area, traj.rho, traj.g)
    except ParameterError as exc:
        raise ParameterError(f"{traj.label or 'trajectory'}: {exc}") from None
    sx, sz = local_noise(traj.x), local_noise(traj.z)
    W2 = W @ W
    Wsq, W2sq, WW2 = W.multiply(W), W2.multiply(W2), W.multiply(W2)
    var = {}
    for name, s in (("x", sx), ("z", sz)):
        s2 = s * s
        var[name] = (Wsq @ s2, W2sq @ s2, WW2 @ s2)  # var(v), var(a), cov(v, a)
    v2 = vx * vx + vz * vz
    v = np.sqrt(v2)
    q = 0.5 * traj.rho * v2 * traj.area / traj.mass  # per unit mass
    s, c = np.sin(gam), np.cos(gam)
    # d(CL, CD)/d(vx, vz, ax, az): through gamma (dCL/dgamma = -CD, dCD/dgamma = CL), v (dC/dv = -2C/v), a
    dg = np.array([vz / v2, -vx / v2])
    dv = np.array([vx / v, vz / v])
    J = np.zeros((t.size, 2, 4))
    for k in range(2):
        J[:, 0, k] = -cd * dg[k] - 2 * cl / v * dv[k]
        J[:, 1, k] = cl * dg[k] - 2 * cd / v * dv[k]
    J[:, 0, 2], J[:, 0, 3] = s / q, c / q
    J[:, 1, 2], J[:, 1, 3] = -c / q, s / q
    C = np.zeros((t.size, 4, 4))
    C[:, 0, 0], C[:, 2, 2], C[:, 0, 2] = var["x"]
    C[:, 1, 1], C[:, 3, 3], C[:, 1, 3] = var["z"]
    C[:, 2, 0], C[:, 3, 1] = C[:, 0, 2], C[:, 1, 3]
    cov = np.einsum("nij,njk,nlk->nil", J, C, J)
    return FilmKinematics(t, traj.x, traj.z, vx, vz, ax, az, gam, cl, cd, sx, sz, cov, W)


@dataclass
class PointwiseEstimate:
    """Step 1: at each sample the angle of attack whose model coefficients are nearest to the measured ones.

    Attributes (rad; coefficients dimensionless): alpha, theta (= alpha - gamma), cl_model, cd_model (the
    nearest point on the model's curves), residual (Mahalanobis distance in units of the measurement's
    standard deviation), distance (Euclidean distance in (CL, CD)), at_edge (the nearest point is an end of the
    data range: the measured coefficients lie beyond what the curves reach).
    """

    alpha: np.ndarray
    theta: np.ndarray
    cl_model: np.ndarray
    cd_model: np.ndarray
    residual: np.ndarray
    distance: np.ndarray
    at_edge: np.ndarray


def pointwise_pitch(kin: FilmKinematics, model: CoefficientModel, n_grid: int = 2001) -> PointwiseEstimate:
    """Step 1 (weighted nearest point): alpha_i = argmin over the data range of
    (C(alpha) - C_i)^T Sigma_i^-1 (C(alpha) - C_i), C = (CL, CD), Sigma_i the covariance of the measured
    (CL_i, CD_i); a grid of ``n_grid`` angles, refined by a parabola through the best three. theta_i =
    alpha_i - gamma_i (eq 2.2)."""
    lo, hi = model.alpha_range
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = math.radians(-30.0), math.radians(90.0)
    a = np.linspace(lo, hi, n_grid)
    L, D = model.clcd(a, outside="extend")
    inv = np.linalg.inv(kin.cov + np.eye(2) * 1e-18)
    dL = L[None, :] - kin.cl[:, None]
    dD = D[None, :] - kin.cd[:, None]
    d2 = inv[:, 0, 0, None] * dL * dL + 2 * inv[:, 0, 1, None] * dL * dD + inv[:, 1, 1, None] * dD * dD
    k = np.argmin(d2, axis=1)
    kk = np.clip(k, 1, n_grid - 2)
    rows = np.arange(k.size)
    y0, y1, y2 = d2[rows, kk - 1], d2[rows, kk], d2[rows, kk + 1]
    den = y0 - 2 * y1 + y2
    shift = np.where(den > 0, 0.5 * (y0 - y2) / np.where(den > 0, den, 1.0), 0.0)
    interior = (k > 0) & (k < n_grid - 1)
    step = a[1] - a[0]
    alpha = np.where(interior, a[kk] + np.clip(shift, -1, 1) * step, a[k])
    cl_m, cd_m = model.clcd(np.clip(alpha, lo, hi), outside="extend")
    e = np.stack([cl_m - kin.cl, cd_m - kin.cd], axis=1)
    maha = np.sqrt(np.maximum(np.einsum("ni,nij,nj->n", e, inv, e), 0.0))
    return PointwiseEstimate(alpha, alpha - kin.gamma, cl_m, cd_m, maha, np.hypot(e[:, 0], e[:, 1]), ~interior)


# --- the pitch spline -----------------------------------------------------------------------------------------
class PitchSpline:
    """theta(t) as a clamped B-spline over the glide (time in s from the first sample ``t0``; rad).

    Before the first and after the last sample the pitch holds its end values.
    """

    def __init__(self, knots, coefficients, t0: float = 0.0, degree: int = DEGREE):
        from scipy.interpolate import BSpline

        self.knots = np.asarray(knots, float)
        self.coefficients = np.asarray(coefficients, float)
        self.t0 = float(t0)
        self.degree = int(degree)
        self.span = (float(self.knots[self.degree]), float(self.knots[-self.degree - 1]))
        self._spl = BSpline(self.knots, self.coefficients, self.degree)
        self._dspl = self._spl.derivative()
        self._basis = BSpline(self.knots, np.eye(self.coefficients.size), self.degree)

    @classmethod
    def uniform(cls, duration: float, spacing: float = KNOT_SPACING_S, t0: float = 0.0, degree: int = DEGREE,
                coefficients=None):
        """Knots every ``spacing`` s (rounded so that a whole number of intervals spans ``duration``)."""
        positive("knot spacing", spacing, "s")
        # counted before anything is allocated (--knot-spacing 1e-9 once took 6 GB before the check)
        check_size(f"coefficients of the pitch spline (duration {duration:.4g} s / knot spacing {spacing:.3g} s)",
                   max(1.0, round(duration / spacing)) + degree, MAX_COEFFICIENTS, how=None)
        m = max(1, int(round(duration / spacing)))
        inner = np.linspace(0.0, duration, m + 1)
        knots = np.concatenate([[0.0] * degree, inner, [duration] * degree])
        nc = m + degree
        return cls(knots, np.zeros(nc) if coefficients is None else coefficients, t0, degree)

    @property
    def spacing(self) -> float:
        return float(self.knots[self.degree + 1] - self.knots[self.degree])

    def with_coefficients(self, c) -> "PitchSpline":
        return PitchSpline(self.knots, c, self.t0, self.degree)

    def _tau(self, t):
        return np.clip(np.asarray(t, float) - self.t0, *self.span)

    def __call__(self, t):
        """theta (rad) at times ``t`` (s, the trajectory's clock)."""
        return self._spl(self._tau(t))

    def rate(self, t):
        """d theta / dt (rad/s); zero outside the glide."""
        tt = np.asarray(t, float) - self.t0
        r = self._dspl(self._tau(t))
        return np.where((tt < self.span[0]) | (tt > self.span[1]), 0.0, r)

    def basis(self, t) -> np.ndarray:
        """d theta / d coefficients at times ``t``: shape t.shape + (n_coefficients,)."""
        return self._basis(self._tau(t))

    def as_dict(self) -> dict:
        return {"degree": self.degree, "t0_s": self.t0, "knots_s": self.knots.tolist(),
                "coefficients_deg": (self.coefficients * DEG).tolist()}


# --- the model driven by a pitch, with sensitivities ----------------------------------------------------------
def hold_model(model: CoefficientModel):
    """``model`` as the FMUs evaluate it: its exact piecewise-polynomial tables (:mod:`glidecore.runtime.tables`,
    fast on plain floats) with CL and CD held at the nearest end outside the data range (``outside='hold'``),
    or :class:`ClampedCoefficients` for a model that has no tables."""
    from ..aero.tabulate import tables_from_model

    try:
        return tables_from_model(model)
    except ParameterError:
        return ClampedCoefficients(model)


class _Pitch:
    """A parameterised pitch (rad): ``kind`` 'spline' (the B-spline's coefficients), 'constant' (one value) or
    'zero' (no parameter)."""

    def __init__(self, kind: str, spline: PitchSpline | None = None):
        self.kind = kind
        self.spline = spline
        self.n = spline.coefficients.size if kind == "spline" else (1 if kind == "constant" else 0)

    def values(self, c, tau) -> np.ndarray:
        if self.kind == "spline":
            return self.spline.with_coefficients(c)(tau)
        return np.full(np.shape(tau), float(c[0]) if self.kind == "constant" else 0.0)

    def basis(self, tau) -> np.ndarray:
        if self.kind == "spline":
            return self.spline.basis(tau)
        return np.ones(np.shape(tau) + (self.n,))


class _Drive:
    """The glide of eq 2.3-2.4 (GlideSystem, physical units; CL and CD held past the data range) driven by a
    parameterised pitch, by classical Runge-Kutta (RK4) with ``substeps`` steps per sample interval, and the
    exact derivatives of that discrete glide with respect to the parameters (the pitch parameters, then the
    launch velocity when it is fitted).

    The steps run on plain floats (the system's scalar path, as in an FMU); the sensitivities take the
    analytic linearisation (GlideSystem.linearization) at every stage at once and propagate
    S_{k+1} = Phi_k S_k + Gamma_k, the RK4 scheme differentiated stage by stage. With the film's 8 ms
    sampling and 2 substeps the discrete glide is within ~1e-9 of the adaptive integration (rtol 1e-10).
    """

    def __init__(self, system: GlideSystem, tau, launch, fit_launch: bool, substeps: int = 2, free=None):
        self.system = system
        self.tau = np.asarray(tau, float)
        self.launch = np.asarray(launch, float)  # x0, z0, vx0, vz0
        self.fit_launch = fit_launch
        # which launch components (of x0, z0, vx0, vz0) are parameters after the pitch's
        self.free = tuple(free) if free is not None else ((2, 3) if fit_launch else ())
        m = int(substeps)
        frac = np.arange(m) / m
        grid = (self.tau[:-1, None] + np.diff(self.tau)[:, None] * frac[None, :]).ravel()
        self.grid = np.append(grid, self.tau[-1])
        self.h = np.diff(self.grid)
        self.t_stage = (self.grid[:-1], self.grid[:-1] + 0.5 * self.h, self.grid[1:])
        self.samples = np.arange(0, self.grid.size, m)

    def run(self, pitch: _Pitch, c, p_launch, sens: bool = True):
        """States (n, 4) at the sample times and, with ``sens``, their derivatives (n, 4, P)."""
        th = [pitch.values(c, ts) for ts in self.t_stage]
        y0 = [float(v) for v in self.launch]
        for i, v in zip(self.free, p_launch):
            y0[i] = float(v)
        x, z, vx, vz = y0
        compiled = None
        if isinstance(self.system.coefficients, CoefficientTables):  # the same loop in C (glidecore.kernels)
            compiled = kernels.drive_rk4(self.system.coefficients, self.system.units == "rescaled", self.system.k,
                                         self.system.g, self.h, th[0], th[1], th[2], (x, z, vx, vz))
        if compiled is not None:
            Y, V = compiled
        else:
            Y, V = self._run_python(th, x, z, vx, vz)
        return self._sensitivities(pitch, th, Y, V, sens)

    def _run_python(self, th, x, z, vx, vz):
        """The RK4 loop on Python floats (what the compiled kernel does, operation for operation)."""
        th1, th2, th3 = (a.tolist() for a in th)
        acc = self.system.accelerations
        hs = self.h.tolist()
        K = len(hs)
        Y = np.empty((K + 1, 4))
        Y[0] = (x, z, vx, vz)
        V = np.empty((4, 2, K))  # stage velocities, for the linearisation
        for k in range(K):
            h = hs[k]
            h2 = 0.5 * h
            a1x, a1z = acc(vx, vz, th1[k], "hold")
            v2x, v2z = vx + h2 * a1x, vz + h2 * a1z
            a2x, a2z = acc(v2x, v2z, th2[k], "hold")
            v3x, v3z = vx + h2 * a2x, vz + h2 * a2z
            a3x, a3z = acc(v3x, v3z, th2[k], "hold")
            v4x, v4z = vx + h * a3x, vz + h * a3z
            a4x, a4z = acc(v4x, v4z, th3[k], "hold")
            V[0, 0, k], V[0, 1, k], V[1, 0, k], V[1, 1, k] = vx, vz, v2x, v2z
            V[2, 0, k], V[2, 1, k], V[3, 0, k], V[3, 1, k] = v3x, v3z, v4x, v4z
            h6 = h / 6.0
            x += h6 * (vx + 2 * v2x + 2 * v3x + v4x)
            z += h6 * (vz + 2 * v2z + 2 * v3z + v4z)
            vx += h6 * (a1x + 2 * a2x + 2 * a3x + a4x)
            vz += h6 * (a1z + 2 * a2z + 2 * a3z + a4z)
            Y[k + 1] = (x, z, vx, vz)
        return Y, V

    def _sensitivities(self, pitch, th, Y, V, sens):
        K = self.h.size
        if not (np.all(np.isfinite(Y))):
            raise ParameterError("the glide could not be integrated (the state is no longer finite)")
        states = Y[self.samples]
        nl = len(self.free)
        P = pitch.n + nl
        if not sens or P == 0:
            return states, None
        lin = self.system.linearization
        stage_pitch = (th[0], th[1], th[1], th[2])
        A, b = [], []
        for s in range(4):
            _, J, fth = lin(V[s, 0], V[s, 1], stage_pitch[s], outside="hold")
            As = np.zeros((K, 4, 4))
            As[:, 0, 2] = As[:, 1, 3] = 1.0
            As[:, 2:, 2:] = np.moveaxis(J, -1, 0)
            bs = np.zeros((K, 4))
            bs[:, 2:] = fth.T
            A.append(As)
            b.append(bs)
        Bm = [pitch.basis(ts) for ts in self.t_stage]
        Bs = (Bm[0], Bm[1], Bm[1], Bm[2])
        hk = self.h[:, None, None]
        eye = np.eye(4)[None]
        M1 = A[0]
        M2 = A[1] @ (eye + 0.5 * hk * M1)
        M3 = A[2] @ (eye + 0.5 * hk * M2)
        M4 = A[3] @ (eye + hk * M3)
        Phi = eye + hk / 6.0 * (M1 + 2 * M2 + 2 * M3 + M4)
        n_p = pitch.n
        Gam = np.zeros((K, 4, P))
        if n_p:
            G1 = b[0][:, :, None] * Bs[0][:, None, :]
            G2 = 0.5 * hk * (A[1] @ G1) + b[1][:, :, None] * Bs[1][:, None, :]
            G3 = 0.5 * hk * (A[2] @ G2) + b[2][:, :, None] * Bs[2][:, None, :]
            G4 = hk * (A[3] @ G3) + b[3][:, :, None] * Bs[3][:, None, :]
            Gam[:, :, :n_p] = hk / 6.0 * (G1 + 2 * G2 + 2 * G3 + G4)
        S = np.zeros((4, P))
        for j, i in enumerate(self.free):
            S[i, n_p + j] = 1.0
        out = np.empty((K + 1, 4, P))
        out[0] = S
        for k in range(K):
            S = Phi[k] @ S + Gam[k]
            out[k + 1] = S
        return states, out[self.samples]


#: samples and degree of the polynomial fitted at the start of a film for its launch state: a cubic over the first
#: whole window (0.64 s at 125 Hz); its velocity at the first sample is within ~1.5 cm/s of the truth on the
#: synthetic glides (a quadratic over the half-window, the moving window's own end, is 1-11 cm/s off)
LAUNCH_SAMPLES, LAUNCH_DEGREE = WINDOW, 3
#: how far the fit may move the launch velocity from the film's estimate (m/s, each component): a guard against
#: absurd states only. The films begin at the end of the ballistic phase, where their first ~0.1 s imply a
#: forward aerodynamic force (negative drag) that no glide of the model has, and polynomial estimates of the
#: velocity at the first sample differ by 0.2-0.7 m/s with the window; the launch velocity is therefore a nuisance
#: parameter of every fit (history, pitch 0 and constant pitch alike), started from the film's estimate
LAUNCH_TOLERANCE = 1.0
#: ... and the launch position from the film's (m, each component), when the positions are fitted
LAUNCH_POSITION_TOLERANCE = 0.05


def film_launch(traj: Trajectory) -> np.ndarray:
    """Launch state (x0, z0, vx0, vz0) at the first sample (m, m/s) from the film: a cubic least-squares fit to
    the first :data:`LAUNCH_SAMPLES` positions, evaluated at the first sample."""
    n = min(LAUNCH_SAMPLES, traj.n)
    tt = traj.t[:n] - traj.t[0]
    out = []
    for y in (traj.x, traj.z):
        c = np.polyfit(tt, y[:n], min(LAUNCH_DEGREE, n - 1))
        out.append((c[-1], c[-2]))
    return np.array([out[0][0], out[1][0], out[0][1], out[1][1]], float)


@dataclass
class _FitResult:
    pitch: _Pitch
    c: np.ndarray
    launch: np.ndarray  # x0, z0, vx0, vz0
    states: np.ndarray
    sens: np.ndarray | None
    J: np.ndarray | None
    J_v: np.ndarray | None
    r_v: np.ndarray
    nfev: int = 0
    success: bool = True
    message: str = ""


class _Problem:
    """The least-squares problem of step 2 for one trajectory."""

    def __init__(self, traj: Trajectory, kin: FilmKinematics, model: CoefficientModel, launch: str,
                 margin: float = ALPHA_MARGIN, weight: float = RANGE_WEIGHT, data: str = "position"):
        if launch not in ("fit", "film"):
            raise ParameterError(f"launch must be 'fit' (refine the film's launch velocity) or 'film', got {launch!r}")
        if data not in ("position", "velocity"):
            raise ParameterError(f"data must be 'position' or 'velocity', got {data!r}")
        self.data = data
        self.traj, self.kin = traj, kin
        self.tau = traj.t - traj.t[0]
        self.W = kin.W
        self.system = GlideSystem(hold_model(model), "physical", traj.scales())
        self.lo, self.hi = (float(a) for a in model.alpha_range)
        self.launch0 = film_launch(traj)
        self.fit_launch = launch == "fit"
        # the launch's free components: the velocity; with position residuals the position too (the film's
        # first positions are as noisy as the others)
        self.free = (() if not self.fit_launch else (0, 1, 2, 3) if data == "position" else (2, 3))
        self.drive = _Drive(self.system, self.tau, self.launch0, self.fit_launch, free=self.free)
        # weights of the velocity residuals: 1 / their standard deviation from the film's noise (W sigma W^T)
        Wsq = self.W.multiply(self.W)
        sd_v = np.concatenate([np.sqrt(Wsq @ kin.sigma_x ** 2), np.sqrt(Wsq @ kin.sigma_z ** 2)])
        # the residuals fitted: positions (white noise, sigma per sample) or the moving window's velocities
        self.sd = np.concatenate([kin.sigma_x, kin.sigma_z]) if data == "position" else sd_v
        self.w = 1.0 / self.sd
        self.margin = margin
        self.weight = weight / float(np.median(sd_v))  # the range penalty in the same (whitened) units
        self._rough = {}

    def roughness_rows(self, spline: PitchSpline) -> np.ndarray:
        """Rows L with ||L c||^2 = integral of theta''(t)^2 dt (rad^2/s^3) over the glide (3-point Gauss-Legendre
        per knot interval, exact for the piecewise-linear theta'' of a cubic)."""
        key = (spline.knots.tobytes(), spline.degree)
        if key not in self._rough:
            from scipy.interpolate import BSpline

            k = spline.degree
            n = spline.coefficients.size
            d2 = BSpline(spline.knots, np.eye(n), k).derivative(2)
            xg, wg = np.polynomial.legendre.leggauss(3)
            br = np.unique(spline.knots)
            R = np.zeros((n, n))
            for a, b in zip(br[:-1], br[1:]):
                tq = 0.5 * (b - a) * xg + 0.5 * (a + b)
                Bq = d2(tq)
                R += (Bq * (0.5 * (b - a) * wg)[:, None]).T @ Bq
            e, U = np.linalg.eigh(0.5 * (R + R.T))
            self._rough[key] = (np.sqrt(np.clip(e, 0.0, None))[:, None] * U.T)
        return self._rough[key]

    def _split(self, pitch: _Pitch, p):
        c = np.asarray(p[:pitch.n], float)
        lv = np.asarray(p[pitch.n:], float)
        return c, lv

    def launch_parameters(self, launch) -> np.ndarray:
        """The free components of a launch state (x0, z0, vx0, vz0): the parameters after the pitch's."""
        return np.asarray(launch, float)[list(self.free)]

    def residual_rows(self, states) -> np.ndarray:
        """Model minus film, unweighted: positions (m) or the moving window's velocities (m/s), x then z."""
        if self.data == "position":
            return np.concatenate([states[:, 0] - self.traj.x, states[:, 1] - self.traj.z])
        W = self.W
        return np.concatenate([W @ states[:, 0] - self.kin.vx, W @ states[:, 1] - self.kin.vz])

    def noise_rows(self, ex, ez) -> np.ndarray:
        """Position noise (columns of ``ex``, ``ez``, m) as it enters the residual rows, unweighted."""
        if self.data == "position":
            return np.vstack([ex, ez])
        return np.vstack([self.W @ ex, self.W @ ez])

    def evaluate(self, pitch: _Pitch, p, penalty: bool, lam: float = 0.0, sens: bool = True):
        """The fit's residual vector and Jacobian at parameters ``p`` (pitch parameters, launch velocity): the
        weighted velocity residuals, the data-range penalty (``penalty``) and the roughness penalty
        sqrt(lam) L c (``lam`` > 0, spline pitch only)."""
        c, lv = self._split(pitch, p)
        states, S = self.drive.run(pitch, c, lv, sens=sens)
        W = self.W
        r_v = self.residual_rows(states)
        launch = self.launch0.copy()
        launch[list(self.free)] = lv
        rows = [self.w * r_v]
        if not sens:  # the residual vector alone (what least_squares asks for at its trial steps)
            if penalty:
                alpha = glide_angle(states[:, 2], states[:, 3]) + pitch.values(c, self.tau)
                rows.append(self.weight * (np.maximum((self.lo + self.margin) - alpha, 0.0)
                                           + np.maximum(alpha - (self.hi - self.margin), 0.0)))
            if lam > 0 and pitch.kind == "spline":
                rows.append(self.roughness_rows(pitch.spline) * math.sqrt(lam) @ c)
            return _FitResult(pitch, c, launch, states, None, None, None, r_v), np.concatenate(rows)
        P = pitch.n + len(self.free)
        if S is None:
            S = np.zeros((self.tau.size, 4, 0))
        if self.data == "position":
            J_v = np.vstack([S[:, 0, :], S[:, 1, :]]) * self.w[:, None]
        else:
            J_v = np.vstack([W @ S[:, 0, :], W @ S[:, 1, :]]) * self.w[:, None]
        jac = [J_v]
        if penalty:
            th = pitch.values(c, self.tau)
            dth = pitch.basis(self.tau)
            vx, vz = states[:, 2], states[:, 3]
            v2 = vx * vx + vz * vz
            alpha = glide_angle(vx, vz) + th
            dalpha = (vz[:, None] * S[:, 2, :] - vx[:, None] * S[:, 3, :]) / v2[:, None]
            dalpha[:, :pitch.n] += dth
            below = (self.lo + self.margin) - alpha
            above = alpha - (self.hi - self.margin)
            rows.append(self.weight * (np.maximum(below, 0.0) + np.maximum(above, 0.0)))
            jac.append(self.weight * (np.where(below[:, None] > 0, -dalpha, 0.0)
                                      + np.where(above[:, None] > 0, dalpha, 0.0)))
        if lam > 0 and pitch.kind == "spline":
            L = self.roughness_rows(pitch.spline) * math.sqrt(lam)
            rows.append(L @ c)
            jac.append(np.hstack([L, np.zeros((L.shape[0], P - pitch.n))]))
        return _FitResult(pitch, c, launch, states, S, np.vstack(jac), J_v, r_v), np.concatenate(rows)

    def noise_products(self, J_v) -> tuple[float, np.ndarray]:
        """(tr Sigma_w, J_w^T Sigma_w J_w): the whitened velocity residuals' noise covariance Sigma_w =
        D^-1 W Sigma_pos W^T D^-1 (x and z blocks), traced and projected on the Jacobian's columns."""
        n = self.tau.size
        if self.data == "position":  # white noise of the weights' sigma: Sigma_w = I
            return float(J_v.shape[0]), J_v.T @ J_v
        M = np.zeros((J_v.shape[1], J_v.shape[1]))
        for blk, sig in ((slice(0, n), self.kin.sigma_x), (slice(n, 2 * n), self.kin.sigma_z)):
            G = self.W.T @ (self.w[blk, None] * J_v[blk])
            M += (G * (sig ** 2)[:, None]).T @ G
        return float(J_v.shape[0]), M  # the whitened rows have unit variance: the trace is their number

    def fit(self, pitch: _Pitch, c0, penalty: bool, lam: float = 0.0, max_nfev: int = 100, p0=None) -> _FitResult:
        from scipy.optimize import least_squares

        if p0 is None:
            p0 = np.concatenate([np.asarray(c0, float), self.launch_parameters(self.launch0)])
        P = p0.size
        if P == 0:
            return self.evaluate(pitch, p0, penalty, lam)[0]
        cache, rcache = {}, {}

        def both(p):
            key = p.tobytes()
            if key not in cache:
                cache.clear()
                cache[key] = self.evaluate(pitch, p, penalty, lam)
            return cache[key]

        def rows(p):  # the residuals without the sensitivities (the trial steps that are rejected need no more)
            key = p.tobytes()
            if key in cache:
                return cache[key][1]
            if key not in rcache:
                rcache.clear()
                rcache[key] = self.evaluate(pitch, p, penalty, lam, sens=False)[1]
            return rcache[key]

        lo = np.full(P, -np.inf)
        hi = np.full(P, np.inf)
        lo[:pitch.n], hi[:pitch.n] = -PITCH_BOUND, PITCH_BOUND
        tol = np.array([LAUNCH_POSITION_TOLERANCE, LAUNCH_POSITION_TOLERANCE, LAUNCH_TOLERANCE, LAUNCH_TOLERANCE])
        idx = list(self.free)
        lo[pitch.n:] = self.launch0[idx] - tol[idx]
        hi[pitch.n:] = self.launch0[idx] + tol[idx]
        p0 = np.clip(p0, lo + 1e-12, hi - 1e-12)
        sol = least_squares(rows, p0, jac=lambda p: both(p)[0].J, bounds=(lo, hi), method="trf",
                            x_scale="jac", max_nfev=max_nfev, xtol=1e-8, ftol=1e-8, gtol=1e-8, tr_solver=TR_SOLVER)
        res = both(sol.x)[0]
        res.nfev, res.success, res.message = int(sol.nfev), bool(sol.status > 0), str(sol.message)
        return res


# --- synthetic glides (the tests' truth) ----------------------------------------------------------------------
#: launch of the synthetic glides: 7 m/s at a glide angle of 35 deg, from the film's usual first point (m, m/s)
SYNTHETIC_LAUNCH = (3.3, -1.5, 7.0 * math.cos(math.radians(35.0)), -7.0 * math.sin(math.radians(35.0)))


def synthetic_glide(theta, duration: float = 2.0, species=DEFAULT_SPECIES, launch=SYNTHETIC_LAUNCH,
                    rate_hz: float = 125.0, noise: NoiseProfile | None = None, factor: float = 1.0, seed: int = 0,
                    recipe: KinematicsRecipe = KinematicsRecipe(), data_dir=None) -> Trajectory:
    """A glide of the model flown with a known pitch ``theta(t)`` (rad, t in s), sampled at ``rate_hz`` like the
    film, with Gaussian position noise ``factor`` times the film's (:func:`film_noise`, or ``noise``) added to
    x and z (seeded). Sizes are the kinematics recipe's average squirrel."""
    from ..simulation import simulate

    model = coefficients_of(species, data_dir)
    sc = recipe.scales()
    x0, z0, vx0, vz0 = launch
    dt = 1.0 / rate_hz
    r = simulate(model, (vx0, vz0), theta, physical=True, scales=sc, t_max=duration, dt=dt, x0=x0)
    if r.status != "time_limit":
        raise ParameterError(f"the synthetic glide stopped early: {r.message}")
    n = int(round(duration * rate_hz)) + 1
    t, x, z = r.t[:n], r.x[:n], r.z[:n] + z0
    if factor:
        prof = noise if noise is not None else film_noise(data_dir)
        sx, sz = prof.sigma((t - t[0]) / (t[-1] - t[0]))
        rng = np.random.default_rng(seed)
        x = x + factor * sx * rng.standard_normal(n)
        z = z + factor * sz * rng.standard_normal(n)
    return Trajectory(t, x, z, recipe.mass, recipe.area, recipe.chord, recipe.rho, recipe.g,
                      f"synthetic glide (noise x {factor:g}, seed {seed})")


# --- step 2: the penalised trajectory fit ---------------------------------------------------------------------
#: roughness weights tried (s^3/rad^2, on whitened residuals), from the smoothest down
#: the trust-region subproblem solver of least_squares: LSMR needs only products with the Jacobian (the dense
#: SVD of "exact" is 100 times slower when OpenBLAS threads compete for a busy machine's cores)
TR_SOLVER = "lsmr"
LAMBDAS = tuple(10.0 ** k for k in range(7, -4, -1))
#: the weights tried stop once Cp has risen this many times in a row
PATIENCE = 3
#: Cp differences smaller than this (in units of the noise variance: about the criterion's own scatter between
#: neighbouring weights) do not choose a rougher fit: the largest weight within it of the smallest Cp is taken
#: (at 16 times the film's noise the plain minimum picked weights down to 0.01 on smooth histories, issue 29)
CP_TOLERANCE = 2.0


def smoothest_within(lams, cp, tol: float) -> int:
    """Index of the largest roughness weight whose criterion is within ``tol`` of the smallest."""
    cp = np.asarray(cp, float)
    ok = np.flatnonzero(cp <= cp.min() + tol)
    return int(ok[np.argmax(np.asarray(lams, float)[ok])])


@dataclass
class _Candidate:
    lam: float
    fit: _FitResult
    rss: float       # whitened residual sum of squares (positions, or velocities)
    tr_as: float     # tr(A Sigma): the fit's share of the (correlated) noise
    tr_asa: float    # tr(A Sigma A^T)
    H: np.ndarray    # J^T J of every residual row (data, range, roughness)
    M: np.ndarray    # J_w^T Sigma_w J_w

    @property
    def expected_rss(self) -> float:
        """E[RSS] if the residual were the film's noise alone: N - 2 tr(A Sigma) + tr(A Sigma A^T)."""
        return self.fit.r_v.size - 2.0 * self.tr_as + self.tr_asa


def _candidate(prob: "_Problem", fit: _FitResult, lam: float) -> _Candidate:
    H = fit.J.T @ fit.J
    _, M = prob.noise_products(fit.J_v)
    Hi = np.linalg.pinv(H, rcond=1e-13, hermitian=True)
    HiM = Hi @ M
    JtJ = fit.J_v.T @ fit.J_v
    rw = prob.w * fit.r_v
    return _Candidate(lam, fit, float(rw @ rw), float(np.trace(HiM)), float(np.trace(HiM @ Hi @ JtJ)), H, M)


def _select(cands: list[_Candidate]) -> tuple[int, float, list[float]]:
    """Mallows' Cp with the film's correlated noise: Cp = RSS - kappa^2 N + 2 kappa^2 tr(A Sigma), with the noise
    scale kappa^2 = max(1, RSS / E[RSS]) of the most flexible fit (what its residual says beyond the film's
    noise counts as noise too). Returns (index of the chosen weight, kappa^2, the Cp values): the largest weight
    whose Cp is within :data:`CP_TOLERANCE` kappa^2 of the smallest (:func:`smoothest_within`)."""
    flex = min(cands, key=lambda c: c.lam)
    kappa2 = max(1.0, flex.rss / max(flex.expected_rss, 1e-12))
    cp = [c.rss - kappa2 * c.fit.r_v.size + 2.0 * kappa2 * c.tr_as for c in cands]
    return smoothest_within([c.lam for c in cands], cp, CP_TOLERANCE * kappa2), kappa2, cp


def _initial_coefficients(spline: PitchSpline, tau, pw: PointwiseEstimate, prob: "_Problem") -> np.ndarray:
    """Step 1 -> step 2: the least-squares spline through the pointwise pitches, samples down-weighted by their
    coefficient-space distance to the curves (w = 1 / (1 + (d / 0.05)^2)) and a light roughness penalty."""
    B = spline.basis(tau)
    w = np.sqrt(1.0 / (1.0 + (pw.distance / 0.05) ** 2))
    L = prob.roughness_rows(spline) * 1e-2
    A = np.vstack([B * w[:, None], L])
    y = np.concatenate([pw.theta * w, np.zeros(L.shape[0])])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return np.clip(c, -PITCH_BOUND + 1e-9, PITCH_BOUND - 1e-9)


def _fit_history(prob: "_Problem", spline: PitchSpline, c0, lambdas=LAMBDAS, max_nfev: int = 100):
    """The penalised fits from the smoothest down, each warm-started from the one before; stops :data:`PATIENCE`
    weights after Cp last fell. Returns (index of the chosen candidate, kappa^2, every candidate, their Cp, the
    residual's :class:`~glidecore.analysis.pitch_calibration.Discrepancy` or None for velocity residuals)."""
    pitch = _Pitch("spline", spline)
    cands: list[_Candidate] = []
    p = None
    rising = 0
    for lam in lambdas:
        fit = prob.fit(pitch, c0, penalty=True, lam=lam, max_nfev=max_nfev, p0=p)
        p = np.concatenate([fit.c, prob.launch_parameters(fit.launch)])
        cands.append(_candidate(prob, fit, lam))
        if len(cands) >= 2:
            _, _, cp = _select(cands)
            rising = rising + 1 if cp[-1] > min(cp[:-1]) else 0
            if rising >= PATIENCE:
                break
    k, kappa2, cp = _select(cands)
    disc = None
    if prob.data == "position":
        flex = min(cands, key=lambda c: c.lam)
        disc = discrepancy(prob.w * flex.fit.r_v, prob.tau.size)
        if disc.structured:
            k, cp = _select_structured(cands, disc, prob.w)
    return k, kappa2, cands, cp, disc


def _select_structured(cands: list[_Candidate], disc, w) -> tuple[int, list[float]]:
    """The roughness choice when the residual is structured (the model cannot fly the glide within the noise):
    :func:`~glidecore.analysis.pitch_calibration.structured_cp`, the residuals counted as the independent samples
    they are worth, so that the choice does not chase a misfit into oscillation (issue 29)."""
    cp = []
    for c in cands:
        Hi = np.linalg.pinv(c.H, rcond=1e-13, hermitian=True)
        df = float(np.trace(Hi @ (c.fit.J_v.T @ c.fit.J_v)))
        cp.append(float(structured_cp(disc, w * c.fit.r_v, df)))
    return smoothest_within([c.lam for c in cands], cp, CP_TOLERANCE), cp


# --- results --------------------------------------------------------------------------------------------------
@dataclass
class ModelComparison:
    """One model glide against the film: RMS errors of x, z (m) and of vx, vz (m/s; both velocities measured alike,
    by the moving window of the kinematics), the combined speed error rms_v = sqrt(mean(dvx^2 + dvz^2)), the time
    its angle of attack spends outside the data range (s; CL and CD are held at the ends there), its pitch
    (deg; None for a history) and its launch velocity (m/s)."""

    name: str
    pitch_deg: float | None
    rms_x: float
    rms_z: float
    rms_vx: float
    rms_vz: float
    rms_v: float
    outside_s: float
    launch: tuple

    def as_dict(self) -> dict:
        return {"name": self.name, "pitch_deg": self.pitch_deg, "rms_x_m": self.rms_x, "rms_z_m": self.rms_z,
                "rms_vx_m_s": self.rms_vx, "rms_vz_m_s": self.rms_vz, "rms_v_m_s": self.rms_v,
                "outside_data_range_s": self.outside_s, "launch_vx_m_s": self.launch[0], "launch_vz_m_s": self.launch[1]}


@dataclass
class ControlEffort:
    """How much pitching a history takes (angles in deg, time in s).

    Attributes
    ----------
    mean_deg, min_deg, max_deg, range_deg : float
        Time-mean, extremes and their difference (the pitch range).
    total_variation_deg : float
        Integral of |d theta/dt| over the glide: the total pitch movement.
    rms_rate_deg_s, max_rate_deg_s : float
        RMS and largest |d theta/dt|.
    beyond : list of dict
        For every fold and Hopf point of the model's pitch bifurcation diagram: {kind, pitch_deg, side, seconds,
        fraction}: the time the pitch spends on the far side of that critical pitch from ``centre_deg`` (where the
        glide flies), where the equilibria it ends or changes (a fold's pair, a Hopf point's focus stability) are
        those of the other side.
    window_deg : (float, float) or None
        The critical pitches nearest to ``centre_deg`` below and above (None where there is none on that side):
        the pitch interval with the equilibrium structure of the branch the glide flies near.
    outside_window_s : float
        Time with the pitch outside ``window_deg``: time during which the glide's equilibrium structure differs
        from that of the pitches it mostly flies.
    duration_s : float
    centre_deg : float
        The history's time-median pitch, which chooses the window.
    """

    mean_deg: float
    min_deg: float
    max_deg: float
    range_deg: float
    total_variation_deg: float
    rms_rate_deg_s: float
    max_rate_deg_s: float
    beyond: list
    window_deg: tuple
    outside_window_s: float
    duration_s: float
    centre_deg: float = 0.0

    def as_dict(self) -> dict:
        return {"mean_deg": self.mean_deg, "min_deg": self.min_deg, "max_deg": self.max_deg,
                "range_deg": self.range_deg, "total_variation_deg": self.total_variation_deg,
                "rms_rate_deg_s": self.rms_rate_deg_s, "max_rate_deg_s": self.max_rate_deg_s,
                "beyond": list(self.beyond), "window_deg": list(self.window_deg),
                "outside_window_s": self.outside_window_s, "outside_window_fraction":
                    self.outside_window_s / self.duration_s if self.duration_s else 0.0, "duration_s": self.duration_s,
                "centre_deg": self.centre_deg, "definitions": EFFORT_DEFINITIONS}


#: what each control-effort number means (in the JSON and docs/guide/pitch-history.md)
EFFORT_DEFINITIONS = {
    "mean_deg": "time-mean of theta(t) over the glide",
    "range_deg": "largest minus smallest theta(t)",
    "total_variation_deg": "integral of |d theta/dt| dt over the glide: the total pitch movement",
    "rms_rate_deg_s": "root mean square of d theta/dt over the glide",
    "centre_deg": "time-median of theta(t): the pitch the glide mostly flies",
    "window_deg": "the folds or Hopf points of the model's pitch bifurcation diagram nearest to centre_deg below and "
                  "above: the pitch interval with the equilibrium structure of the branch the glide flies near",
    "outside_window_s": "time with theta(t) outside window_deg",
    "beyond": "per fold or Hopf point: time with theta(t) on its far side from centre_deg",
}
#: what the comparison numbers mean
METRIC_DEFINITIONS = {
    "error_reduction": "1 - rms_v(history) / rms_v(pitch 0), rms_v the RMS of the speed error of the model glide "
                       "against the film (both measured by the 81-point moving window); null (n/a) when pitch 0 "
                       "already "
                       "fits within the film's noise (pitch_0_noise_ratio <= 1)",
    "pitch_0_noise_ratio": "the pitch-0 fit's whitened velocity residual sum of squares over the 99th percentile of "
                           "the film noise's own (parametric bootstrap of the noise)",
    "band": "theta +- the 95th percentile of |theta* - truth| at each sample, theta* the pitch refitted in a "
            "parametric bootstrap of the film's noise (roughness choice included; with the structured residual's "
            "covariance when the model cannot fly the glide within the noise), truth the bootstrap's less smoothed fit",
}


def critical_pitches(model) -> list[tuple[str, float]]:
    """(kind, pitch in rad) of every fold ('fold') and Hopf point ('Hopf') of the model's bifurcation diagram."""
    from .bifurcation import critical_points

    d = critical_points(model)
    return sorted([("fold", float(f.pitch)) for f in d.folds] + [("Hopf", float(h.pitch)) for h in d.hopf],
                  key=lambda x: x[1])


def control_effort(spline: PitchSpline, t0: float, duration: float, critical: list, n: int = 4001,
                   centre: float | None = None) -> ControlEffort:
    """The :class:`ControlEffort` of ``spline`` over [t0, t0 + duration] (s), on ``n`` points.

    The window is the interval between the consecutive critical pitches that holds ``centre`` (rad; default the
    history's time-median pitch: where the glide flies, and so the equilibrium branch it flies near), not the
    interval around pitch 0 (issue 29: a glider whose stable branch lies at negative pitch spent its whole glide
    "beyond the critical pitches nearest 0")."""
    tt = t0 + np.linspace(0.0, duration, n)
    th = spline(tt)
    rate = np.abs(spline.rate(tt))
    dt = duration / (n - 1)
    c = float(np.median(th)) if centre is None else float(centre)

    def integral(y):
        return float(np.sum(0.5 * (y[1:] + y[:-1])) * dt)

    beyond = []
    for kind, pc in critical:
        side = "above" if pc > c else "below"
        mask = (th > pc) if pc > c else (th < pc)
        sec = integral(mask.astype(float))
        beyond.append({"kind": kind, "pitch_deg": pc * DEG, "side": side, "seconds": sec,
                       "fraction": sec / duration if duration else 0.0})
    below = [pc for _, pc in critical if pc <= c]
    above = [pc for _, pc in critical if pc > c]
    lo = max(below) if below else None
    hi = min(above) if above else None
    out = np.zeros(th.size, bool)
    if lo is not None:
        out |= th < lo
    if hi is not None:
        out |= th > hi
    return ControlEffort(integral(th) / duration * DEG, float(th.min() * DEG), float(th.max() * DEG),
                         float((th.max() - th.min()) * DEG), integral(rate) * DEG,
                         math.sqrt(integral(rate ** 2) / duration) * DEG, float(rate.max() * DEG), beyond,
                         (None if lo is None else lo * DEG, None if hi is None else hi * DEG),
                         integral(out.astype(float)), float(duration), c * DEG)


@dataclass
class PitchHistory:
    """The pitch history of one glide (issue 23): SI units at the edges, radians inside.

    Attributes
    ----------
    label, species : str
        The glide and the coefficient model.
    trial : int or None
    t : ndarray
        Sample times (s, the trajectory's clock).
    theta, theta_sd : ndarray
        The fitted pitch at the samples and its standard deviation (rad).
    spline : PitchSpline
        theta(t) itself (time in s on the trajectory's clock; rad).
    pointwise : PointwiseEstimate
        Step 1.
    film : FilmKinematics
    model : ndarray, shape (n, 4)
        The reproduced glide at the samples: x, z (m), vx, vz (m/s).
    comparisons : dict
        'history', 'pitch_0', 'constant': :class:`ModelComparison` each.
    constant_pitch, constant_sd : float
        The best constant pitch and its standard deviation (rad).
    effort : ControlEffort
    error_reduction : float or None
        1 - rms_v(history) / rms_v(pitch 0): the fraction of the pitch-0 model's velocity error removed; None
        ("n/a") when pitch 0 already fits within the film's noise (``pitch_0_noise_ratio`` <= 1).
    pitch_0_noise_ratio : float
        The pitch-0 fit's whitened residual sum of squares over the 99th percentile of the film noise's own (from
        the band's bootstrap): <= 1 means pitch 0 reproduces the film as well as its noise allows.
    fit_check : FitCheck
        Whether the model can fly the glide within the film's noise (:mod:`glidecore.analysis.pitch_calibration`).
    bootstrap : BootstrapBand
        The band's parametric bootstrap.
    launch, launch_film : ndarray
        Launch state (x0, z0, vx0, vz0; m, m/s) of the reproduced glide and the film's estimate.
    lam, kappa2 : float
        The roughness weight chosen (s^3/rad^2 on whitened residuals) and the noise scale (misfit / film noise).
    trajectory : Trajectory
    """

    label: str
    species: str
    trial: int | None
    t: np.ndarray
    theta: np.ndarray
    theta_sd: np.ndarray
    spline: PitchSpline
    pointwise: PointwiseEstimate
    film: FilmKinematics = field(repr=False)
    model: np.ndarray = field(repr=False)
    model_velocity: np.ndarray = field(repr=False)
    comparisons: dict = field(default_factory=dict)
    constant_pitch: float = 0.0
    constant_sd: float = 0.0
    effort: ControlEffort | None = None
    error_reduction: float | None = 0.0
    pitch_0_noise_ratio: float = float("inf")
    fit_check: FitCheck | None = None
    bootstrap: BootstrapBand | None = field(default=None, repr=False)
    discrepancy: Discrepancy | None = field(default=None, repr=False)
    launch: np.ndarray = field(default_factory=lambda: np.zeros(4))
    launch_film: np.ndarray = field(default_factory=lambda: np.zeros(4))
    lam: float = 0.0
    kappa2: float = 1.0
    fits: list = field(default_factory=list, repr=False)
    trajectory: Trajectory | None = field(default=None, repr=False)
    launch_mode: str = "fit"
    coefficient_sd: np.ndarray | None = field(default=None, repr=False)
    seconds: float = 0.0
    species_model: object = field(default=None, repr=False)
    data_kind: str = "position"

    # --- derived ---------------------------------------------------------------------------------------------
    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def band(self, z: float = BAND_Z) -> tuple[np.ndarray, np.ndarray]:
        """The pointwise 95 % band (rad) of theta at the samples."""
        return self.theta - z * self.theta_sd, self.theta + z * self.theta_sd

    def pitch_function(self):
        """theta as a function of the time since the first sample (s -> rad), for :func:`glidecore.simulate`
        and :class:`glidecore.GlideSystem` (which start the clock at 0)."""
        s, t0 = self.spline, self.t0
        return lambda t: float(s(t0 + t))

    @property
    def gamma_model(self) -> np.ndarray:
        """Glide angle of the reproduced glide (rad)."""
        return glide_angle(self.model[:, 2], self.model[:, 3])

    @property
    def mean_pitch(self) -> float:
        """Time-mean pitch over the glide (rad)."""
        return self.effort.mean_deg / DEG

    def binned_mean_pitch(self, lo_deg: float = 10.0, hi_deg: float = 44.0) -> float:
        """Mean pitch (rad) over the samples whose measured glide angle lies in the kinematics' bins
        (10-44 deg: the samples the pooled fit was made from)."""
        g = self.film.gamma * DEG
        m = (g >= lo_deg) & (g < hi_deg)
        return float(np.mean(self.theta[m])) if m.any() else float("nan")

    def fmu_input(self, step: float) -> np.ndarray:
        """The pitch as an fmpy input table (structured array: time in s from 0, pitch in rad) for a
        co-simulation with communication step ``step``: the row at t_k holds theta(t_k + step / 2), so that the
        value the FMU holds over [t_k, t_k + step] is the midpoint value (error O(step^2))."""
        positive("step", step, "s")
        n = int(math.floor(self.duration / step + 1e-9))
        tk = np.arange(n + 1) * step
        vals = self.spline(self.t0 + np.minimum(tk + 0.5 * step, self.duration))
        out = np.zeros(tk.size, dtype=[("time", float), ("pitch", float)])
        out["time"], out["pitch"] = tk, vals
        return out

    def columns(self) -> dict:
        """CSV columns (one row per sample): time, fitted pitch and band, step 1, glide angles, film and model."""
        lo, hi = self.band()
        return {"t_s": self.t, "theta_deg": self.theta * DEG, "theta_lo_deg": lo * DEG, "theta_hi_deg": hi * DEG,
                "theta_pointwise_deg": self.pointwise.theta * DEG, "residual_pointwise": self.pointwise.residual,
                "distance_pointwise": self.pointwise.distance, "gamma_film_deg": self.film.gamma * DEG,
                "gamma_model_deg": self.gamma_model * DEG, "alpha_model_deg": (self.gamma_model + self.theta) * DEG,
                "x_film_m": self.film.x, "z_film_m": self.film.z, "x_model_m": self.model[:, 0],
                "z_model_m": self.model[:, 1], "vx_film_m_s": self.film.vx, "vz_film_m_s": self.film.vz,
                "vx_model_m_s": self.model_velocity[:, 0], "vz_model_m_s": self.model_velocity[:, 1],
                "cl_film": self.film.cl, "cd_film": self.film.cd}

    def summary(self) -> dict:
        """The headline numbers (no time series)."""
        c = self.comparisons
        e = self.effort
        return {"label": self.label, "trial": self.trial, "mean_pitch_deg": e.mean_deg,
                "binned_mean_pitch_deg": self.binned_mean_pitch() * DEG, "min_pitch_deg": e.min_deg,
                "max_pitch_deg": e.max_deg, "range_deg": e.range_deg, "total_variation_deg": e.total_variation_deg,
                "outside_window_s": e.outside_window_s, "constant_pitch_deg": self.constant_pitch * DEG,
                "rms_v_history_m_s": c["history"].rms_v, "rms_v_pitch_0_m_s": c["pitch_0"].rms_v,
                "rms_v_constant_m_s": c["constant"].rms_v, "error_reduction": self.error_reduction,
                "window_deg": list(e.window_deg), "centre_deg": e.centre_deg,
                "reliable": None if self.fit_check is None else self.fit_check.reliable,
                "fit_check": None if self.fit_check is None else self.fit_check.line(),
                "pointwise_median_distance": float(np.median(self.pointwise.distance)),
                "pointwise_at_edge_fraction": float(np.mean(self.pointwise.at_edge))}

    def as_dict(self, series: bool = True) -> dict:
        """JSON-ready (``glide pitch-history --json``): method, launch, pitch summary, effort, comparisons and (with
        ``series``) the per-sample columns as lists. Angles in degrees, SI units."""
        tr = self.trajectory
        d = {"label": self.label, "trial": self.trial, "species": self.species,
             "units": "SI (s, m, m/s); angles in degrees",
             "animal": None if tr is None else {"mass_kg": tr.mass, "area_m2": tr.area, "chord_m": tr.chord,
                                                "rho_kg_m3": tr.rho, "g_m_s2": tr.g, "epsilon": tr.scales().epsilon},
             "method": {"knot_spacing_s": self.spline.spacing, "degree": self.spline.degree,
                        "coefficients": int(self.spline.coefficients.size), "window": WINDOW,
                        "roughness_weight": self.lam, "noise_scale_kappa2": self.kappa2,
                        "roughness_weights_tried": [f.lam for f in self.fits], "launch": self.launch_mode,
                        "launch_tolerance_m_s": LAUNCH_TOLERANCE, "alpha_margin_deg": ALPHA_MARGIN * DEG,
                        "band": "95 % pointwise: " + METRIC_DEFINITIONS["band"],
                        "bootstrap": None if self.bootstrap is None else self.bootstrap.as_dict(),
                        "residuals": self.data_kind,
                        "discrepancy": None if self.discrepancy is None else self.discrepancy.as_dict(),
                        "seconds": self.seconds},
             "noise": {"sigma_x_m_median": float(np.median(self.film.sigma_x)),
                       "sigma_z_m_median": float(np.median(self.film.sigma_z))},
             "launch": {"x0_m": self.launch[0], "z0_m": self.launch[1], "vx0_m_s": self.launch[2],
                        "vz0_m_s": self.launch[3], "film_vx0_m_s": self.launch_film[2],
                        "film_vz0_m_s": self.launch_film[3]},
             "summary": self.summary(),
             "constant_pitch_deg": self.constant_pitch * DEG, "constant_pitch_sd_deg": self.constant_sd * DEG,
             "effort": self.effort.as_dict(),
             "comparisons": {k: v.as_dict() for k, v in self.comparisons.items()},
             "error_reduction": self.error_reduction, "pitch_0_noise_ratio": self.pitch_0_noise_ratio,
             "fit_check": None if self.fit_check is None else self.fit_check.as_dict(),
             "definitions": METRIC_DEFINITIONS,
             "pointwise": {"median_residual": float(np.median(self.pointwise.residual)),
                           "median_distance": float(np.median(self.pointwise.distance)),
                           "at_edge_fraction": float(np.mean(self.pointwise.at_edge))},
             "spline": self.spline.as_dict()}
        if series:
            d["series"] = {k: np.asarray(v, float).tolist() for k, v in self.columns().items()}
        return d


def _comparison(prob: "_Problem", fit: _FitResult, name: str, pitch_deg) -> ModelComparison:
    W = prob.W
    st = fit.states
    dvx = W @ st[:, 0] - prob.kin.vx
    dvz = W @ st[:, 1] - prob.kin.vz
    th = fit.pitch.values(fit.c, prob.tau)
    alpha = glide_angle(st[:, 2], st[:, 3]) + th
    outside = (alpha < prob.lo) | (alpha > prob.hi)
    dt = np.diff(prob.tau)
    out_s = float(np.sum(dt * 0.5 * (outside[1:] + outside[:-1])))

    def rms(a):
        return float(np.sqrt(np.mean(a * a)))

    return ModelComparison(name, pitch_deg, rms(st[:, 0] - prob.traj.x), rms(st[:, 1] - prob.traj.z), rms(dvx),
                           rms(dvz), float(np.sqrt(np.mean(dvx * dvx + dvz * dvz))), out_s,
                           (float(fit.launch[2]), float(fit.launch[3])))


def pitch_history(glide, species=DEFAULT_SPECIES, *, knot_spacing: float = KNOT_SPACING_S, launch: str = "fit",
                  lambdas=LAMBDAS, critical=None, data_dir=None, max_nfev: int = 60, resamples: int = RESAMPLES,
                  seed: int = 0, data: str = "position") -> PitchHistory:
    """Estimate the pitch history theta(t) of a glide (the two steps of the module docstring).

    Parameters
    ----------
    glide : int or Trajectory
        A filmed trial's number (Bahlman et al. 2013; the 15 of the pooled fit, or any other of the file), or a
        :class:`Trajectory` (t in s, x and z in m, the animal's mass, area, chord), e.g. from
        :func:`glidecore.analysis.trajectory_file.read_trajectory_csv`.
    species : str, Species or CoefficientModel
        The coefficient model (default the pooled ``kinematic_squirrel``; the wind-tunnel ``squirrel`` or any
        other works the same way).
    knot_spacing : float
        Spacing of the pitch spline's knots (s); default :data:`KNOT_SPACING_S`.
    launch : {'fit', 'film'}
        Refine the film's launch velocity with the pitch (within :data:`LAUNCH_TOLERANCE`), or keep it.
    lambdas : sequence of float
        Roughness weights to try, largest first (Mallows' Cp picks one).
    critical : list, optional
        (kind, pitch rad) of the folds and Hopf points (default: from the model's bifurcation diagram).
    resamples, seed : int
        The band's parametric bootstrap (:func:`glidecore.analysis.pitch_calibration.bootstrap_band`).
    data : {'position', 'velocity'}
        Fit the film's positions (default) or its moving-window velocities (the method before issue 29).

    Returns
    -------
    PitchHistory
    """
    import time

    t_start = time.perf_counter()
    traj = trial_trajectory(glide, data_dir) if isinstance(glide, (int, np.integer)) else glide
    if not isinstance(traj, Trajectory):
        raise ParameterError(f"a glide is a trial number or a Trajectory, got {type(glide).__name__}")
    spline0 = PitchSpline.uniform(traj.duration, knot_spacing)  # the knots counted before any work
    check_size(f"{traj.label or 'trajectory'}: samples", traj.n, MAX_SAMPLES, how=None, bytes_each=BYTES_PER_SAMPLE,
               seconds_each=SECONDS_PER_SAMPLE)
    model = coefficients_of(species, data_dir)
    kin = film_kinematics(traj)
    pw = pointwise_pitch(kin, model)
    prob = _Problem(traj, kin, model, launch, data=data)
    c0 = _initial_coefficients(spline0, prob.tau, pw, prob)
    k_best, kappa2, cands, _, disc = _fit_history(prob, spline0, c0, lambdas, max_nfev)
    best = cands[k_best]
    fit = best.fit
    # the coefficients' covariance: sandwich with the film noise (scaled by kappa2, or the structured residual's
    # covariance), the penalties acting as priors
    Hi = np.linalg.pinv(best.H, rcond=1e-13, hermitian=True)
    if disc is not None and disc.structured:
        cov = Hi @ disc.project(fit.J_v) @ Hi
    else:
        cov = kappa2 * Hi @ best.M @ Hi
    n_c = spline0.coefficients.size
    cc = cov[:n_c, :n_c]
    # the band: the film's noise through the whole fit (roughness choice included) and the smoothing bias
    boot = bootstrap_band(prob, cands, k_best, kappa2, spline0, resamples=resamples, seed=seed, discrepancy=disc)
    theta_sd = boot.sd
    spline = PitchSpline(spline0.knots, fit.c, traj.t[0], spline0.degree)
    model_traj = Trajectory(traj.t, fit.states[:, 0], fit.states[:, 1], traj.mass, traj.area, traj.chord, traj.rho,
                            traj.g, traj.label)
    check = fit_check(kappa2, best.rss, boot, coefficient_distance(kin, film_kinematics(model_traj)), pw.at_edge)
    # the comparisons: pitch 0 and the best constant pitch, launch handled alike
    zero = prob.fit(_Pitch("zero"), [], penalty=False, max_nfev=max_nfev)
    c_start = float(np.clip(np.mean(pw.theta), -PITCH_BOUND / 2, PITCH_BOUND / 2))
    const = prob.fit(_Pitch("constant"), [c_start], penalty=False, max_nfev=max_nfev)
    cand_c = _candidate(prob, const, 0.0)
    Hc = np.linalg.pinv(cand_c.H, rcond=1e-13, hermitian=True)
    kc = max(1.0, cand_c.rss / max(cand_c.expected_rss, 1e-12))
    const_sd = float(math.sqrt(max((kc * Hc @ cand_c.M @ Hc)[0, 0], 0.0)))
    comps = {"history": _comparison(prob, fit, "history", None), "pitch_0": _comparison(prob, zero, "pitch 0", 0.0),
             "constant": _comparison(prob, const, "best constant pitch", float(const.c[0] * DEG))}
    crit = critical_pitches(model) if critical is None else critical
    effort = control_effort(spline, traj.t[0], traj.duration, crit)
    W = prob.W
    mv = np.column_stack([W @ fit.states[:, 0], W @ fit.states[:, 1]])
    # "error removed" means something only when pitch 0 leaves more than the film's noise to remove
    r0 = prob.w * zero.r_v
    zero_ratio = float(r0 @ r0) / float(np.quantile(boot.noise_rss, ZERO_FITS_QUANTILE))
    red = None
    if zero_ratio > 1.0 and comps["pitch_0"].rms_v > 0:
        red = float(1.0 - comps["history"].rms_v / comps["pitch_0"].rms_v)
    return PitchHistory(
        label=traj.label, species=species_name(species) or getattr(model, "name", ""), trial=traj.trial, t=traj.t,
        theta=spline(traj.t), theta_sd=theta_sd, spline=spline, pointwise=pw, film=kin, model=fit.states,
        model_velocity=mv, comparisons=comps, constant_pitch=float(const.c[0]), constant_sd=const_sd, effort=effort,
        error_reduction=red, pitch_0_noise_ratio=zero_ratio, fit_check=check, bootstrap=boot, discrepancy=disc,
        launch=fit.launch, launch_film=prob.launch0, lam=best.lam, kappa2=kappa2,
        fits=cands, trajectory=traj, launch_mode=launch, coefficient_sd=np.sqrt(np.maximum(np.diag(cc), 0.0)),
        seconds=time.perf_counter() - t_start, species_model=model, data_kind=data)


# --- the 15 trials --------------------------------------------------------------------------------------------
@dataclass
class TrialHistories:
    """Pitch histories of several filmed trials and the mean pitch over them (deg) with its 95 % interval
    (Student t over the trials' time-mean pitches; and over their means on the samples of the kinematics'
    glide-angle bins, 10-44 deg, the samples the pooled fit was made from)."""

    histories: list
    species: str
    mean_pitch_deg: float
    mean_pitch_interval_deg: tuple
    binned_mean_pitch_deg: float
    binned_mean_pitch_interval_deg: tuple
    constant_pitch_deg: float
    constant_pitch_interval_deg: tuple
    mean_error_reduction: float | None

    def rows(self) -> list[dict]:
        return [h.summary() for h in self.histories]

    def as_dict(self, series: bool = False) -> dict:
        return {"species": self.species, "trials": [h.trial for h in self.histories],
                "mean_pitch_deg": self.mean_pitch_deg, "mean_pitch_interval_deg": list(self.mean_pitch_interval_deg),
                "binned_mean_pitch_deg": self.binned_mean_pitch_deg,
                "binned_mean_pitch_interval_deg": list(self.binned_mean_pitch_interval_deg),
                "constant_pitch_deg": self.constant_pitch_deg,
                "constant_pitch_interval_deg": list(self.constant_pitch_interval_deg),
                "mean_error_reduction": self.mean_error_reduction, "rows": self.rows(),
                "histories": [h.as_dict(series=series) for h in self.histories]}


def mean_interval(values, level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Mean and its Student-t interval."""
    from scipy import stats

    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    m = float(v.mean())
    if v.size < 2:
        return m, (m, m)
    half = float(stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return m, (m - half, m + half)


def trial_histories(trials=None, species=DEFAULT_SPECIES, data_dir=None, progress: bool = False, jobs: int = 1,
                    **kwargs) -> TrialHistories:
    """:func:`pitch_history` of every trial (default: the 15 of the pooled fit), with a progress bar.

    ``jobs``: trials fitted in parallel worker processes (1: in this process); the histories are the same
    numbers either way (each trial's fit is independent), in the order of ``trials``."""
    from tqdm import tqdm

    if not (isinstance(jobs, int) and not isinstance(jobs, bool) and jobs >= 1):
        raise ParameterError(f"jobs must be a whole number >= 1, got {jobs!r}")
    numbers = selected_trials(data_dir) if trials is None else [int(n) for n in trials]
    model = coefficients_of(species, data_dir)
    crit = critical_pitches(model)
    bar = tqdm(total=len(numbers), desc="pitch histories", unit="trial", disable=not progress, leave=False)
    try:
        if jobs == 1 or len(numbers) <= 1:
            out = []
            for n in numbers:
                out.append(pitch_history(n, model, critical=crit, data_dir=data_dir, **kwargs))
                bar.update(1)
        else:
            from ..io.processes import run_in_pool

            done = {}

            def collect(n, fut):
                done[n] = fut.result()
                bar.update(1)

            run_in_pool(jobs, pitch_history, [(n, (n, model), dict(critical=crit, data_dir=data_dir, **kwargs))
                                              for n in numbers], collect)
            out = [done[n] for n in numbers]  # in the order of the trials
    finally:
        bar.close()
    name = species_name(species) or getattr(model, "name", "")
    for h in out:
        h.species = name
    m, iv = mean_interval([h.effort.mean_deg for h in out])
    mb, ivb = mean_interval([h.binned_mean_pitch() * DEG for h in out])
    mc, ivc = mean_interval([h.constant_pitch * DEG for h in out])
    reds = [h.error_reduction for h in out if h.error_reduction is not None]
    return TrialHistories(out, name, m, iv, mb, ivb, mc, ivc, float(np.mean(reds)) if reds else None)


# --- the FMU --------------------------------------------------------------------------------------------------
@dataclass
class FmuCheck:
    """The glide FMU driven by a pitch history (fmpy, pitch as an input table) against the library's glide.

    ``max_abs``: largest |FMU - library| of x, z (m), vx, vz (m/s); ``max_rel``: the same divided by each
    variable's largest magnitude over the glide; ``n``: compared communication points; ``step`` (s).
    ``library_vs_fit``: largest difference (m, m/s) between the library's adaptive glide and the fit's RK4 glide
    at the film's samples.
    """

    fmu: str
    step: float
    n: int
    max_abs: dict
    max_rel: float
    library_vs_fit: float

    def as_dict(self) -> dict:
        return {"fmu": self.fmu, "step_s": self.step, "n": self.n, "max_abs": self.max_abs, "max_rel": self.max_rel,
                "library_vs_fit": self.library_vs_fit}


def library_glide(history: PitchHistory, dt: float | None = None, species=None, data_dir=None):
    """The library's glide (:func:`glidecore.simulate`, physical units, adaptive RK45 at rtol 1e-10) from the
    history's launch state driven by its pitch; times from 0 at the first sample. z is shifted by the launch
    height (simulate starts at z = 0 when no ground is given)."""
    from ..simulation import simulate

    model = coefficients_of(species if species is not None else history.species_model, data_dir)
    tr = history.trajectory
    x0, z0, vx0, vz0 = (float(v) for v in history.launch)
    r = simulate(model, (vx0, vz0), history.pitch_function(), physical=True, scales=tr.scales(),
                 t_max=history.duration, dt=dt, x0=x0)
    r.z = r.z + z0
    return r


def drive_fmu(history: PitchHistory, fmu_path, step: float = 1e-3, fmi_type: str = "CoSimulation",
              data_dir=None) -> FmuCheck:
    """Run the glide FMU at ``fmu_path`` (any glide FMU of the history's species: Python or native, FMI 2 or
    3) in fmpy with the history as its pitch input table (:meth:`PitchHistory.fmu_input`), the launch state
    and the animal's sizes as start values, and compare its x, z, vx, vz with the library's glide
    (:func:`library_glide`) at every communication point."""
    from fmpy import simulate_fmu

    tr = history.trajectory
    x0, z0, vx0, vz0 = (float(v) for v in history.launch)
    start = {"x0": x0, "z0": z0, "vx0": vx0, "vz0": vz0, "mass": tr.mass, "area": tr.area, "chord": tr.chord,
             "rho": tr.rho, "g": tr.g, "rescaled": False}
    stop = step * math.floor(history.duration / step + 1e-9)
    res = simulate_fmu(str(fmu_path), fmi_type=fmi_type, start_time=0.0, stop_time=stop, output_interval=step,
                       input=history.fmu_input(step), start_values=start, output=["x", "z", "vx", "vz"])
    lib = library_glide(history, dt=step, data_dir=data_dir)
    n = min(res["time"].size, lib.t.size)
    if not np.allclose(res["time"][:n], lib.t[:n], rtol=0, atol=1e-9):
        raise ParameterError("the FMU's communication points do not match the library's output times")
    max_abs, rel = {}, 0.0
    for k in ("x", "z", "vx", "vz"):
        a, b = res[k][:n], getattr(lib, k)[:n]
        d = float(np.max(np.abs(a - b)))
        max_abs[k] = d
        rel = max(rel, d / max(float(np.max(np.abs(b))), 1e-12))
    # the library against the fit's own RK4 glide at the samples
    tau = history.t - history.t0
    from ..simulation import simulate as _sim

    model = coefficients_of(history.species_model, data_dir)
    li = _sim(model, (vx0, vz0), history.pitch_function(), physical=True, scales=tr.scales(),
              t_max=history.duration, x0=x0, dt=float(np.median(np.diff(tau))))
    m = min(li.t.size, tau.size)
    lvf = 0.0
    if np.allclose(li.t[:m], tau[:m], atol=1e-9):
        lib4 = np.column_stack([li.x[:m], li.z[:m] + z0, li.vx[:m], li.vz[:m]])
        lvf = float(np.max(np.abs(lib4 - history.model[:m])))
    else:
        lvf = float("nan")
    return FmuCheck(str(fmu_path), step, int(n), max_abs, rel, lvf)
