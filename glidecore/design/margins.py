"""The numbers of the design problem (:mod:`glidecore.design.targets`): margins that keep the designed types
clear of their boundaries, the grids and segments the rows hold on, the limits' margin and the search box."""

from __future__ import annotations

import math

DEG = 180.0 / math.pi
#: margins that keep the designed types clear of their boundaries (so that the written curves, an
#: interpolant of the design, and small perturbations keep them)
M_TAU = 0.15
M_DELTA = 0.15
M_DISC = 0.5
M_DDELTA = 1.0  # |d Delta / d alpha| at a fold, per rad
M_THETA_DEG = 0.1  # how far outside a window a pitch must stay (deg)
M_LYAP = 1e-3
M_REL = 0.02  # margins of the stability margin (of its bound) and of the damping ratio (of its range)
M_SENS = 0.02  # of the larger bound of d gamma*/d theta (at least 1)
#: an equilibrium target that is 'alone' at its pitch: any other stable equilibrium is this far (deg) away in
#: pitch, and angles of attack within ALONE_SKIP_DEG of the target's own are its own branch
M_ALONE_DEG = 0.25
ALONE_SKIP_DEG = 3.0
SEGMENT_POINTS = 16
#: the probe problem of the refinement (:func:`glidecore.design.refine`): its grids and segments
DENSE_STEP_DEG = 0.05
DENSE_POINTS = 400
#: margin of the limits on the change and on CD (a fraction of the limit at each angle), so that the curves
#: between the grid points keep the limit
LIMIT_MARGIN = 1e-3
#: the coefficients' box, in units of the largest change allowed on each basis function's support
SEARCH_BOX = 3.0
#: the sharpness of the smooth maximum (in units of each condition's scale)
SMAX_K = 12.0
#: grid (deg) of the window conditions (no saddle, no Hopf point)
WINDOW_STEP_DEG = 1.0
MIN_GAP_DEG = 0.5
