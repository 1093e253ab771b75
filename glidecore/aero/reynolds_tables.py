"""The exact two-dimensional tables (:class:`glidecore.runtime.reynolds.ReynoldsTables`) of a Reynolds family.

Each member's fitted curves become exact piecewise polynomials in alpha (:func:`~glidecore.aero.tabulate.tables_from_model`)
and each of the family's weights w_i(ln Re) (:meth:`glidecore.aero.reynolds.ReynoldsFamily.weights`: the natural
cubic spline's cardinal functions, or linear for two members) an exact piecewise polynomial in ln Re, taken from
the same scipy spline the family evaluates. The tables therefore give the family's CL(alpha, Re) and CD(alpha, Re)
to rounding; ``tests/test_reynolds_glide.py`` checks it.
"""

from __future__ import annotations

import numpy as np

from ..runtime.reynolds import ReynoldsTables
from ..runtime.tables import Piecewise
from .tabulate import tables_from_model


def family_tables(family) -> ReynoldsTables:
    """The :class:`ReynoldsTables` of ``family`` (a :class:`~glidecore.aero.reynolds.ReynoldsFamily`)."""
    x = family._x
    if family._w is None:  # two members: w_0 = 1 - t, w_1 = t with t = (x - x_0) / (x_1 - x_0)
        s = 1.0 / (x[1] - x[0])
        weights = [Piecewise(x, [[-s, 1.0]]), Piecewise(x, [[s, 0.0]])]
    else:
        c = family._w.c  # (4, n - 1, n): highest power first, piece, member
        weights = [Piecewise(x, c[:, :, j].T) for j in range(x.size)]
    members = [tables_from_model(m, source=f"{family.name} at Re {r:g}") for r, m in zip(family.reynolds,
                                                                                           family.models)]
    return ReynoldsTables(members, np.asarray(x).tolist(), weights, family.name)
