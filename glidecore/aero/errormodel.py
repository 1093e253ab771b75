"""The error model of a species' points: what they are (measured, digitised, computed) and their errors.

Used by :mod:`glidecore.analysis.evidence` (the noise of its ensemble), by the species (what their files
state, :meth:`glidecore.species.species.Species.point_errors`) and by the report's uncertainty section.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fitting import noise_sigma

#: noise of a curve (relative to its range) below which its points count as clean (a computed polar)
CLEAN_NOISE = 1e-3


def is_clean(fit) -> bool:
    """Whether the points of one fitted curve (a SplineFit) have no scatter to speak of (see
    :data:`CLEAN_NOISE`)."""
    span = float(np.ptp(fit.values))
    return span > 0 and noise_sigma(fit.alpha, fit.values) < CLEAN_NOISE * span


@dataclass(frozen=True)
class PointErrors:
    """The error model of a species' points.

    ``kind`` is 'measured' (Gaussian errors of the given standard deviations: ``size`` = (sd_cl, sd_cd), each a
    number for the whole curve or an array with one per point), 'digitised' (``size`` = a fraction of each
    point's magnitude, :func:`glidecore.aero.digitisation.perturb_points`, or an absolute (CL, CD) pair) or
    'computed' (a solver's polar: no noise, ``size`` None). ``source`` says where it comes from.
    """

    kind: str
    size: object = None
    source: str = ""

    def perturbation(self):
        """The argument of :func:`~glidecore.aero.digitisation.perturb_points`, or None for no noise."""
        if self.kind == "computed":
            return None
        if self.kind == "digitised" and not isinstance(self.size, tuple):
            return ("relative", float(self.size))
        return ("absolute", self.size)

    def describe(self) -> str:
        """The error model in words."""
        if self.kind == "computed":
            return "computed polar: no measurement noise (convergence artefacts are looked for instead)"
        if self.kind == "digitised":
            if isinstance(self.size, tuple):
                return f"digitised points: Gaussian errors of {self.size[0]:g} in C_L and {self.size[1]:g} in C_D"
            return f"digitised points: Gaussian errors of {100 * float(self.size):g} % of each point's magnitude"
        sd_cl, sd_cd = self.size
        if np.ndim(sd_cl) or np.ndim(sd_cd):
            return "measured points: Gaussian errors of the standard deviations given for each point"
        return f"measured points: Gaussian errors of sd {float(sd_cl):g} in C_L and {float(sd_cd):g} in C_D"

    def as_dict(self) -> dict:
        size = self.size
        if self.kind == "measured":
            size = [np.asarray(s, float).tolist() for s in size]
        elif isinstance(size, tuple):
            size = list(size)
        return {"kind": self.kind, "size": size, "source": self.source, "text": self.describe()}
