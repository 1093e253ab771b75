"""The results of a pitch history: :class:`PitchHistory` (theta(t), its band, the reproduced glide, the fit check),
:class:`ControlEffort` (how much pitching it takes, against the folds and Hopf points of the model's bifurcation
diagram) and :class:`ModelComparison` (one model glide against the film), with the definitions of their numbers.

SI units at the edges, radians inside; ``as_dict`` gives angles in degrees (keys ending in ``_deg``). Part of
:mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...checks import positive
from ...runtime.system import glide_angle
from ..pitch_calibration import BootstrapBand, Discrepancy, FitCheck
from .film import Trajectory
from .kinematics import LAUNCH_TOLERANCE, WINDOW, FilmKinematics, PointwiseEstimate
from .pitch import DEG, PitchSpline
from .problem import ALPHA_MARGIN

#: confidence level of the pitch band
BAND_Z = 1.959963984540054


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
    from ..bifurcation import critical_points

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

    def _repr_html_(self) -> str:
        """The pitch's summary (deg), the fit, the RMS errors against the film (SI) and the first samples (what
        Jupyter shows; :mod:`glidecore.analysis.pitch_history.html`)."""
        from .html import history_html

        return history_html(self)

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
