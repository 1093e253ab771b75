"""The film: a sampled glide (:class:`Trajectory`), the filmed trials, the film's position noise (SI section 4:
digitisation errors grow along a glide) and synthetic glides of known pitch, the tests' truth.

SI units (s, m, kg, m^2); part of :mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np

from ...aero.kinematics import KinematicsRecipe
from ...checks import positive
from ...errors import ParameterError
from ...scaling import RHO_AIR, G, Scales
from ...species import coefficients_of

#: order of the differences that estimate the position noise (white noise: var(diff^q) = C(2q, q) sigma^2)
DIFF_ORDER = 4
#: samples over which the local noise level is averaged
NOISE_WINDOW = 41
#: smallest position noise assumed (m): keeps the metric of step 1 finite for noise-free synthetic data
NOISE_FLOOR = 1e-6
#: default species: the pooled fit of the filmed glides
DEFAULT_SPECIES = "kinematic_squirrel"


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
    from ...aero.kinematics import analyse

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
    from ...aero.kinematics import analyse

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


# --- synthetic glides (the tests' truth) ----------------------------------------------------------------------
#: launch of the synthetic glides: 7 m/s at a glide angle of 35 deg, from the film's usual first point (m, m/s)
SYNTHETIC_LAUNCH = (3.3, -1.5, 7.0 * math.cos(math.radians(35.0)), -7.0 * math.sin(math.radians(35.0)))


def synthetic_glide(theta, duration: float = 2.0, species=DEFAULT_SPECIES, launch=SYNTHETIC_LAUNCH,
                    rate_hz: float = 125.0, noise: NoiseProfile | None = None, factor: float = 1.0, seed: int = 0,
                    recipe: KinematicsRecipe = KinematicsRecipe(), data_dir=None) -> Trajectory:
    """A glide of the model flown with a known pitch ``theta(t)`` (rad, t in s), sampled at ``rate_hz`` like the
    film, with Gaussian position noise ``factor`` times the film's (:func:`film_noise`, or ``noise``) added to
    x and z (seeded). Sizes are the kinematics recipe's average squirrel."""
    from ...simulation import simulate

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

