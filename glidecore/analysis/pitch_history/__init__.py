"""Pitch histories of filmed glides: which pitch theta(t) makes the model fly a measured glide, and how much
control that is (issue 23; the question the paper's conclusion leaves open, section 5 and SI section 4).

The kinematic squirrel's coefficients were made by assuming pitch 0 throughout every filmed glide (SI
section 4). Here the assumption is turned around: given a coefficient model (by default that pooled fit,
``kinematic_squirrel``; any species may be given), find the pitch history theta(t) with which the model
of eq 2.3-2.4 (physical units, eq 2.5-2.6 rescaled) reproduces a sampled trajectory t, x, z.

Units: SI at the edges of this package (s, m, m/s, kg, m^2) and radians inside; every ``as_dict`` and CSV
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
   from GlideSystem.linearization: f, d f/d(vx, vz), d f/d theta;
   :class:`glidecore.integrate.rk4_sensitivity.SensitivityDrive`).

Outputs: theta(t) with a 95 % band (:mod:`glidecore.analysis.pitch_calibration`: a parametric bootstrap of the
film's noise through the whole fit, the roughness choice included, with a model-discrepancy term when the
residuals are structured; its coverage on glides of known pitch is tests/test_pitch_history_coverage.py), the
verdict whether the model can fly the glide at all (:class:`~glidecore.analysis.pitch_calibration.FitCheck`),
the reproduced trajectory against the film (RMS of x, z, vx, vz) beside pitch 0 and the best constant pitch
(fitted the same way, launch included), the control effort (pitch range, integral of |d theta/dt|, time beyond
the folds and Hopf points of the model's bifurcation diagram around the pitch the glide flies), and the
fraction of the pitch-0 model's velocity error that the history removes (n/a when pitch 0 fits within the
noise). :func:`glidecore.fmu.pitch_drive.drive_fmu` runs the glide FMU in fmpy with the history as its pitch
input table and compares it with the library's trajectory.

Outside the data range the comparisons (pitch 0, constant pitch) hold CL and CD at the nearest end of the
range, as the FMUs do (:class:`ClampedCoefficients`); the time they spend there is reported.

Where each part lives (everything is re-exported here):

:mod:`~glidecore.analysis.pitch_history.film`
    :class:`Trajectory`, the filmed trials, the film's noise (:class:`NoiseProfile`), :func:`synthetic_glide`.
:mod:`~glidecore.analysis.pitch_history.kinematics`
    :func:`film_kinematics`, the moving-window matrix, step 1 (:func:`pointwise_pitch`), :func:`film_launch`.
:mod:`~glidecore.analysis.pitch_history.pitch`
    :class:`PitchSpline` and the parameterised pitches the fits drive the glide with.
:mod:`~glidecore.analysis.pitch_history.problem`
    The least-squares problem of step 2 (residuals, penalties, exact Jacobian, the bounded fit) and
    :func:`hold_model`.
:mod:`~glidecore.analysis.pitch_history.fit`
    The roughness choice (Mallows' Cp) and :func:`pitch_history`.
:mod:`~glidecore.analysis.pitch_history.result`
    :class:`PitchHistory`, :class:`ControlEffort`, :class:`ModelComparison`.
:mod:`~glidecore.analysis.pitch_history.trials`
    :func:`trial_histories` (:class:`TrialHistories`).

The RK4 glide with sensitivities is :mod:`glidecore.integrate.rk4_sensitivity` (which chooses between the
compiled kernel and the Python loop); the fmpy run is :mod:`glidecore.fmu.pitch_drive`.
"""

from __future__ import annotations

from ...errors import ParameterError
from ...integrate.rk4_sensitivity import SensitivityDrive
from .film import (DEFAULT_SPECIES, DIFF_ORDER, NOISE_FLOOR, NOISE_WINDOW, SYNTHETIC_LAUNCH, NoiseProfile, Trajectory,
                   difference_noise, film_noise, local_noise, selected_trials, synthetic_glide, trial_trajectory)
from .fit import (BYTES_PER_SAMPLE, CP_TOLERANCE, LAMBDAS, PATIENCE, SECONDS_PER_SAMPLE, ZERO_FITS_QUANTILE,
                  pitch_history, smoothest_within)
from .kinematics import (LAUNCH_DEGREE, LAUNCH_POSITION_TOLERANCE, LAUNCH_SAMPLES, LAUNCH_TOLERANCE, MAX_SAMPLES,
                         WINDOW, FilmKinematics, PointwiseEstimate, film_kinematics, film_launch, pointwise_pitch,
                         window_matrix)
from .pitch import DEG, DEGREE, KNOT_SPACING_S, MAX_COEFFICIENTS, PitchSpline, _Pitch
from .problem import (ALPHA_MARGIN, PITCH_BOUND, RANGE_WEIGHT, TR_SOLVER, ClampedCoefficients, _Problem,
                      hold_model)
from .result import (BAND_Z, EFFORT_DEFINITIONS, METRIC_DEFINITIONS, ControlEffort, ModelComparison, PitchHistory,
                     control_effort, critical_pitches)
from .trials import TrialHistories, mean_interval, trial_histories

#: the drive of the fits under its name before issue 35 (tests/test_kernels.py)
_Drive = SensitivityDrive

__all__ = ["pitch_history", "PitchHistory", "trial_histories", "TrialHistories", "Trajectory", "ControlEffort",
           "ModelComparison", "PitchSpline", "NoiseProfile", "FilmKinematics", "PointwiseEstimate",
           "ClampedCoefficients", "trial_trajectory", "selected_trials", "synthetic_glide", "film_noise",
           "difference_noise", "local_noise", "film_kinematics", "film_launch", "pointwise_pitch", "window_matrix",
           "hold_model", "control_effort", "critical_pitches", "mean_interval", "smoothest_within",
           "DEFAULT_SPECIES", "DIFF_ORDER", "NOISE_FLOOR", "NOISE_WINDOW", "SYNTHETIC_LAUNCH", "BYTES_PER_SAMPLE",
           "CP_TOLERANCE", "LAMBDAS", "PATIENCE", "SECONDS_PER_SAMPLE", "ZERO_FITS_QUANTILE", "LAUNCH_DEGREE",
           "LAUNCH_POSITION_TOLERANCE", "LAUNCH_SAMPLES", "LAUNCH_TOLERANCE", "MAX_SAMPLES", "WINDOW", "DEG", "DEGREE",
           "KNOT_SPACING_S", "MAX_COEFFICIENTS", "ALPHA_MARGIN", "PITCH_BOUND", "RANGE_WEIGHT", "TR_SOLVER", "BAND_Z",
           "EFFORT_DEFINITIONS", "METRIC_DEFINITIONS", "ParameterError"]
