"""Physical units through the universal glide scaling parameter epsilon.

Three systems of units appear in the paper (SI section 2):

* physical: seconds, metres, m/s, m/s^2;
* non-dimensional (overbar): time in sqrt(c/g), length in c, velocity in
  sqrt(c g), acceleration in g;
* rescaled (overhat), the units of the equations of motion (2.5)-(2.8):
  t_hat = sqrt(eps) t_bar, v_hat = sqrt(eps) v_bar, x_hat = eps x_bar,
  a_hat = a_bar.

With eps = rho c S / (2 m) = rho g c / (2 W_S) (eq 2.4) the rescaled scales
are (SI eq 2.5-2.6, main text eq 4.1)::

    T = sqrt(c / (g eps)) = sqrt(2 W_S / (rho g^2))     [s]
    L = c / eps           = 2 W_S / (rho g)             [m]
    V = L / T             = sqrt(2 W_S / rho)           [m/s]
    A = g                                               [m/s^2]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import positive
from .errors import ParameterError

RHO_AIR = 1.204  #: air density at 20 C, kg/m^3 (the kinematics recipe's value)
G = 9.81  #: gravitational acceleration, m/s^2

QUANTITIES = ("time", "length", "velocity", "acceleration")


@dataclass(frozen=True)
class Scales:
    """Unit conversions of one glider.

    Parameters
    ----------
    epsilon : float
        Universal glide scaling parameter (dimensionless), eq 2.4.
    chord : float
        Characteristic chord length c in metres.
    g : float
        Gravitational acceleration in m/s^2.
    """

    epsilon: float
    chord: float
    g: float = G

    def __post_init__(self):
        positive("epsilon", self.epsilon)
        positive("chord", self.chord, "m")
        positive("g", self.g, "m/s^2")

    # --- constructors -------------------------------------------------------
    @classmethod
    def from_mass_area(cls, mass: float, chord: float, area: float, rho: float = RHO_AIR, g: float = G):
        """Scales from mass (kg), chord (m), projected area (m^2) and air density (kg/m^3): eps = rho c S / (2 m), eq 2.4."""
        m = positive("mass", mass, "kg")
        c = positive("chord", chord, "m")
        s = positive("area", area, "m^2")
        r = positive("air density", rho, "kg/m^3")
        return cls(r * c * s / (2.0 * m), c, positive("g", g, "m/s^2"))

    @classmethod
    def from_wing_loading(cls, wing_loading: float, chord: float, rho: float = RHO_AIR, g: float = G):
        """Scales from wing loading W_S = m g / S (N/m^2), chord (m), air density: eps = rho g c / (2 W_S), eq 2.4."""
        w = positive("wing loading", wing_loading, "N/m^2")
        c = positive("chord", chord, "m")
        r = positive("air density", rho, "kg/m^3")
        gg = positive("g", g, "m/s^2")
        return cls(r * gg * c / (2.0 * w), c, gg)

    # --- rescaled units (SI eq 2.5-2.6) ------------------------------------
    @property
    def time(self) -> float:
        """Seconds per rescaled time unit, T = sqrt(c / (g eps))."""
        return float(np.sqrt(self.chord / (self.g * self.epsilon)))

    @property
    def length(self) -> float:
        """Metres per rescaled length unit, L = c / eps."""
        return self.chord / self.epsilon

    @property
    def velocity(self) -> float:
        """m/s per rescaled velocity unit, V = sqrt(c g / eps)."""
        return float(np.sqrt(self.chord * self.g / self.epsilon))

    @property
    def acceleration(self) -> float:
        """m/s^2 per rescaled acceleration unit (= g)."""
        return self.g

    def wing_loading(self, rho: float = RHO_AIR) -> float:
        """Wing loading W_S = rho g c / (2 eps) in N/m^2 implied by epsilon at air density rho."""
        return positive("air density", rho, "kg/m^3") * self.g * self.chord / (2.0 * self.epsilon)

    def _scale(self, quantity: str) -> float:
        if quantity not in QUANTITIES:
            raise ParameterError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
        return getattr(self, quantity)

    def _nondim_factor(self, quantity: str) -> float:
        """Rescaled value = factor * non-dimensional value (SI eq 2.3)."""
        self._scale(quantity)
        return {"time": np.sqrt(self.epsilon), "length": self.epsilon,
                "velocity": np.sqrt(self.epsilon), "acceleration": 1.0}[quantity]

    def to_physical(self, quantity: str, rescaled):
        """Rescaled -> physical (SI units) for 'time', 'length', 'velocity' or 'acceleration'."""
        return np.asarray(rescaled, dtype=float) * self._scale(quantity)

    def to_rescaled(self, quantity: str, physical):
        """Physical (SI units) -> rescaled."""
        return np.asarray(physical, dtype=float) / self._scale(quantity)

    def rescaled_to_nondim(self, quantity: str, rescaled):
        """Rescaled (hat) -> non-dimensional (bar), SI eq 2.3: t_bar = t_hat / sqrt(eps), x_bar = x_hat / eps."""
        return np.asarray(rescaled, dtype=float) / self._nondim_factor(quantity)

    def nondim_to_rescaled(self, quantity: str, nondim):
        """Non-dimensional (bar) -> rescaled (hat)."""
        return np.asarray(nondim, dtype=float) * self._nondim_factor(quantity)

    def nondim_to_physical(self, quantity: str, nondim):
        """Non-dimensional (bar) -> physical: t = sqrt(c/g) t_bar, x = c x_bar, v = sqrt(c g) v_bar, a = g a_bar."""
        return self.to_physical(quantity, self.nondim_to_rescaled(quantity, nondim))
