"""The least-squares problem of step 2 of a pitch history for one trajectory: the residuals (the film's positions,
or its moving-window velocities, whitened by the film's noise), the data-range and roughness penalties, their
exact Jacobian and the bounded trust-region fit (``scipy.optimize.least_squares``).

The glide is that of :class:`glidecore.runtime.system.GlideSystem` (eq 2.3-2.4, physical units) with CL and CD
held at the ends of the data range, integrated with its sensitivities by
:class:`glidecore.integrate.rk4_sensitivity.SensitivityDrive`. SI units, angles in rad; part of
:mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...aero.coefficients import CoefficientModel
from ...errors import ParameterError
from ...integrate.rk4_sensitivity import SensitivityDrive
from ...runtime.system import GlideSystem, glide_angle
from .film import Trajectory
from .kinematics import LAUNCH_POSITION_TOLERANCE, LAUNCH_TOLERANCE, FilmKinematics, film_launch
from .pitch import PitchSpline, _Pitch

#: the fitted angle of attack stays this far inside the data range (rad)
ALPHA_MARGIN = math.radians(0.05)
#: weight of the data-range penalty: m/s of velocity residual per rad beyond the margin
RANGE_WEIGHT = 200.0
#: bound on the spline coefficients (rad): the pitch stays within it (convex hull of a B-spline)
PITCH_BOUND = math.radians(75.0)
#: the trust-region subproblem solver of least_squares: LSMR needs only products with the Jacobian (the dense
#: SVD of "exact" is 100 times slower when OpenBLAS threads compete for a busy machine's cores)
TR_SOLVER = "lsmr"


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


def hold_model(model: CoefficientModel):
    """``model`` as the FMUs evaluate it: its exact piecewise-polynomial tables (:mod:`glidecore.runtime.tables`,
    fast on plain floats) with CL and CD held at the nearest end outside the data range (``outside='hold'``),
    or :class:`ClampedCoefficients` for a model that has no tables."""
    from ...aero.tabulate import tables_from_model

    try:
        return tables_from_model(model)
    except ParameterError:
        return ClampedCoefficients(model)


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
        self.drive = SensitivityDrive(self.system, self.tau, self.launch0, self.fit_launch, free=self.free)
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
