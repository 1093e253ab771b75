"""Step 2 of a pitch history: the penalised trajectory fits from the smoothest down, the roughness weight chosen
by Mallows' Cp (or, when the residual is structured, by
:func:`glidecore.analysis.pitch_calibration.structured_cp`), and :func:`pitch_history`, which puts the two steps,
the band, the comparisons and the control effort together.

SI units, angles in rad inside; part of :mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError
from ...io.limits import check_size
from ...runtime.system import glide_angle
from ...species import coefficients_of, species_name
from ..pitch_calibration import RESAMPLES, bootstrap_band, coefficient_distance, discrepancy, fit_check, structured_cp
from .film import DEFAULT_SPECIES, Trajectory, trial_trajectory
from .kinematics import MAX_SAMPLES, PointwiseEstimate, film_kinematics, pointwise_pitch
from .pitch import DEG, KNOT_SPACING_S, PitchSpline, _Pitch
from .problem import PITCH_BOUND, _FitResult, _Problem
from .result import ModelComparison, PitchHistory, control_effort, critical_pitches

#: roughness weights tried (s^3/rad^2, on whitened residuals), from the smoothest down
LAMBDAS = tuple(10.0 ** k for k in range(7, -4, -1))
#: the weights tried stop once Cp has risen this many times in a row
PATIENCE = 3
#: Cp differences smaller than this (in units of the noise variance: about the criterion's own scatter between
#: neighbouring weights) do not choose a rougher fit: the largest weight within it of the smallest Cp is taken
#: (at 16 times the film's noise the plain minimum picked weights down to 0.01 on smooth histories, issue 29)
CP_TOLERANCE = 2.0
#: memory and time of a fit per sample (measured here: 3.4 GB for 50,000 samples before the fit; with the band's
#: bootstrap, trial 8's 252 samples took 7.6 s of CPU with the kernels and 13.2 s without, 0.03 and 0.05 s each)
BYTES_PER_SAMPLE = 70_000.0
SECONDS_PER_SAMPLE = 0.05
#: quantile of the film noise's own residual sum of squares below which pitch 0 "fits within the noise"
ZERO_FITS_QUANTILE = 0.99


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
