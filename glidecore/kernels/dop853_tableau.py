"""The numbers of glide's DOP853, defined once for its two loops: the numpy one
(:mod:`glidecore.integrate.dop853`) and the C one of the kernels (``glide_dop853.h``, generated from this module by
:func:`glidecore.kernels.header.dop853_header`).

They live here, below the integration layer, so that the kernels' header is made without importing
glidecore.integrate (which imports the kernels: no import circle); glidecore.integrate.dop853 takes them from here
under the same names.
"""

from __future__ import annotations

from scipy.integrate._ivp import dop853_coefficients as _tableau

#: scipy's DOP853 tableau (stages, a, b, c, the 5th- and 3rd-order error weights)
N_STAGES = _tableau.N_STAGES
A = _tableau.A[:N_STAGES, :N_STAGES]
B = _tableau.B
C = _tableau.C[:N_STAGES]
E3 = _tableau.E3
E5 = _tableau.E5
#: scipy's step-size controller: safety factor, bounds on the change of a step, exponent 1/(order + 1)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EXPONENT = -1.0 / 8.0
#: a copy whose next step is below this many units in the last place of its time stops (Stop.STEP_LIMIT)
TINY_STEP = 10
#: locating a crossing: Illinois on the step's cubic Hermite to this fraction of the step, at most this often
HERMITE_TOL, HERMITE_ITERATIONS = 1e-10, 60
#: then brackets of these half-widths (fractions of the step) around that estimate, the first that the real
#: solution crosses, refined by Illinois on fresh DOP853 steps to LOCATE_TOL in t (at most LOCATE_ITERATIONS
#: times) or until |margin| <= LOCATE_G_TOL on the outside
WIDEN = (1e-6, 1e-4, 1e-2)
LOCATE_TOL, LOCATE_ITERATIONS, LOCATE_G_TOL = 1e-13, 40, 1e-14
