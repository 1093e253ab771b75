"""The film's kinematics (SI section 4) and step 1 of a pitch history: velocities and accelerations by the moving
window, CL and CD from the pitch-free force balance with their covariance, the pointwise pitch (the nearest point
on the model's curves) and the launch state.

SI units, angles in rad; part of :mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...aero.coefficients import CoefficientModel
from ...aero.differentiation import moving_window_slope
from ...aero.kinematics import KinematicsRecipe, force_coefficients
from ...errors import ParameterError
from ...io.limits import check_size
from .film import Trajectory, local_noise

#: the moving window of the kinematics (SI section 4): 81 samples, 0.64 s at 125 Hz
WINDOW = KinematicsRecipe().window
#: limits of one fit (samples of the trajectory)
MAX_SAMPLES = 10_000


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
