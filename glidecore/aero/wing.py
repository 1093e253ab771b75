"""A finite wing's curves from its section's polar, by Prandtl's lifting-line theory.

A section polar (XFOIL, XFLR5, NeuralFoil) is the flow past an infinite wing. A wing of aspect ratio AR
and span efficiency (Oswald factor) e sheds a trailing vortex sheet whose downwash turns the flow at the
wing by the induced angle

    alpha_i = CL / (pi e AR)

(radians), so that the wing at angle of attack alpha meets the flow at the section's angle
alpha_2d = alpha - alpha_i, and the lift, tilted back by alpha_i, has the induced drag CL alpha_i:

    alpha = alpha_2d + CL / (pi e AR),     CL = cl(alpha_2d),     CD = cd(alpha_2d) + CL^2 / (pi e AR).

A section of lift slope a0 gives the wing the lift slope a = a0 / (1 + a0 / (pi e AR)); the thin airfoil's
a0 = 2 pi gives the classic a = 2 pi / (1 + 2 / (e AR)). The wing's points are made from every point of
the polar and fitted as the polar's points are (:mod:`glidecore.aero.fitting`).

**Validity.** Lifting-line theory assumes attached flow with a lift that grows with the angle: it holds
from the section's negative stall (its smallest CL) to its stall (its largest CL), and there this module
applies the formulas above exactly. Past stall the flow separates and no lifting-line model applies; glide
then holds the induced angle at its value at stall (alpha_i = CL_max / (pi e AR)) and keeps the induced
drag CL alpha_i, so that the wing's curves continue the section's, shifted, with no jump. Results past
stall are the section's post-stall curves at a fixed downwash, stated as such (:meth:`FiniteWing.validity`),
not a prediction of a wing's post-stall flow. A stall at an end of the polar is no stall: the range is
then valid to that end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataFileError, ParameterError


@dataclass(frozen=True)
class FiniteWing:
    """A wing of aspect ratio ``aspect_ratio`` (span^2 / area) and Oswald span efficiency ``oswald``.

    Parameters
    ----------
    aspect_ratio : float
        AR = b^2 / S, positive (animal gliders: 1-10).
    oswald : float
        e in (0, 1]: 1 for an elliptic loading, about 0.7-0.95 for real wings.

    Raises
    ------
    ParameterError
        An aspect ratio that is not a finite positive number, or e outside (0, 1].
    """

    aspect_ratio: float
    oswald: float = 1.0

    def __post_init__(self):
        ar, e = self.aspect_ratio, self.oswald
        if isinstance(ar, bool) or not isinstance(ar, (int, float)) or not np.isfinite(ar) or ar <= 0:
            raise ParameterError(f"aspect_ratio must be a finite positive number, got {ar!r}")
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not np.isfinite(e) or not 0 < e <= 1:
            raise ParameterError(f"oswald (span efficiency e) must be in (0, 1], got {e!r}")

    @property
    def k(self) -> float:
        """1 / (pi e AR): the induced angle (rad) and induced drag per CL and per CL^2."""
        return 1.0 / (np.pi * self.oswald * self.aspect_ratio)

    def lift_slope(self, a0: float) -> float:
        """The wing's lift slope a0 / (1 + a0 / (pi e AR)) of a section of slope ``a0`` (both per radian)."""
        return a0 / (1.0 + a0 * self.k)

    def describe(self) -> dict:
        return {"aspect_ratio": float(self.aspect_ratio), "oswald": float(self.oswald)}

    def transform(self, alpha_deg, cl, cd, path="the polar") -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """The wing's points (alpha_deg, CL, CD) from the section's, and what was valid.

        Parameters
        ----------
        alpha_deg, cl, cd : array_like
            The section's points, angles in degrees, strictly increasing.
        path : str
            Named in errors.

        Returns
        -------
        alpha_deg, cl, cd : ndarray
            The wing's angles (degrees), lift and drag coefficients at the same points.
        info : dict
            ``stall_deg`` / ``negative_stall_deg``: the section's and the wing's angles of the largest and
            smallest CL (None at an end of the polar), ``valid_deg``: the wing's angles between them.
        """
        a = np.asarray(alpha_deg, float)
        cl = np.asarray(cl, float)
        cd = np.asarray(cd, float)
        n = a.size
        i_max, i_min = int(np.argmax(cl)), int(np.argmin(cl))
        held = cl.copy()
        stall = i_max if 0 < i_max < n - 1 else None
        neg = i_min if 0 < i_min < n - 1 else None
        if stall is not None:
            held[stall + 1:] = cl[stall]
        if neg is not None:
            held[:neg] = cl[neg]
        alpha_i = self.k * held
        aw = a + np.rad2deg(alpha_i)
        d = np.diff(aw)
        if np.any(d <= 0):
            i = int(np.flatnonzero(d <= 0)[0])
            raise DataFileError(path, f"the wing's angles of attack do not increase between the section's {a[i]:g} "
                                      f"and {a[i + 1]:g} deg (the lift falls faster than pi e AR per radian before "
                                      "stall): lifting-line theory does not apply there; trim the polar with "
                                      "[fit] keep_deg")
        cdw = cd + cl * alpha_i
        info = {"stall_deg": None if stall is None else [float(a[stall]), float(aw[stall])],
                "negative_stall_deg": None if neg is None else [float(a[neg]), float(aw[neg])],
                "valid_deg": [float(aw[0 if neg is None else neg]), float(aw[-1 if stall is None else stall])]}
        return aw, cl.copy(), cdw, info

    def validity(self, info: dict) -> str:
        """One sentence: where the lifting-line curves hold and what is done past stall."""
        lo, hi = info["valid_deg"]
        lo_what = "the section's negative stall" if info["negative_stall_deg"] else "the polar's first angle"
        hi_what = "the section's stall" if info["stall_deg"] else "the polar's last angle"
        text = (f"lifting-line theory (AR {self.aspect_ratio:g}, e {self.oswald:g}) applies from {lo:.2f} deg "
                f"({lo_what}) to {hi:.2f} deg ({hi_what}), in the wing's angles of attack")
        if info["negative_stall_deg"] or info["stall_deg"]:
            text += ("; past stall the induced angle is held at its value at stall (the section's post-stall "
                     "curves at a fixed downwash: not a prediction of a wing's post-stall flow)")
        return text
