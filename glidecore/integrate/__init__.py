"""The integration layer: every trajectory glide computes is integrated here.

One vocabulary of stops (:class:`Stop`), built once from a :class:`~glidecore.runtime.system.GlideSystem`
(:mod:`~glidecore.integrate.stops`); one table of tolerances (:data:`TOLERANCES`); and the methods, by name:

``"RK45"``, ``"DOP853"``
    scipy's adaptive Dormand-Prince 5(4) and 8(5,3) on one trajectory with named stop events
    (:func:`solve_one`): one glide (:func:`glidecore.simulate`), a manifold branch, the orbit solver's flow;
``"DOP853-many"``
    DOP853 on many trajectories at once, each with its own step, stops located on the edge
    (:func:`glidecore.integrate.dop853.solve_many`): the paths of velocity polar diagrams, all manifold
    branches of a pitch together, the slider's frames, described as glides by
    :func:`~glidecore.integrate.dop853.solve_glides`, which runs the same algorithm compiled
    (:func:`glidecore.kernels.dop853_glides`) where it can;
``"RK4-ensemble"``
    fixed-step classical Runge-Kutta on thousands of launches sampled on one time grid, frozen when they leave
    the data range or are captured by a target (:func:`glidecore.integrate.rk4.ensemble`): basins;
``"DP54-float"``
    Dormand-Prince 5(4) on plain floats with events (:class:`glidecore.runtime.stepping.Stepper`): the FMUs'
    integrator, which the native FMUs' C port mirrors operation for operation. It lives in
    :mod:`glidecore.runtime` because every Python FMU carries that package and nothing else.

Where a loop has a compiled twin (:mod:`glidecore.kernels`), one place picks which runs,
:mod:`glidecore.integrate.backend`; nothing outside this package calls a kernel's integrator. The orbit
shooting's variational system and its flow (solve_ivp's DOP853, or the whole flow in C) are
:mod:`glidecore.integrate.variational`.

Many glides integrated together come back as one result type, :class:`ManyGlides` (one :class:`Stop`
per glide, its end time and velocity, its samples), stored as each glide's steps (``Paths``) or on one
time grid (``Ensemble``), see :mod:`glidecore.integrate.results`.

The pitch-history fit (:mod:`glidecore.analysis.pitch_history`) differentiates its fixed RK4 discretisation
exactly (its sensitivities are those of the discrete glide), which is a model, not an integrator choice; it
stops nowhere. That RK4 with forward sensitivities is
:class:`~glidecore.integrate.rk4_sensitivity.SensitivityDrive`, which runs the compiled kernel
(:func:`glidecore.kernels.drive_rk4`) or its Python loop; the pitch comes down to it as a duck-typed object
(``n``, ``values``, ``basis``), so this layer imports nothing of the analyses.
"""

from ..runtime.stepping import Stepper
from .dop853 import ManySolution, hermite, solve_glides, solve_many
from .one import METHODS, OneSolution, solve_one
from .results import ManyGlides
from .rk4 import ensemble
from .stops import (STOP_REASONS, Stop, StopEvent, box_events, box_margin, capture_events, data_range_event,
                    ground_event, margin_stop, velocity_margin)
from .tolerances import TOLERANCES

__all__ = ["Stop", "STOP_REASONS", "StopEvent", "TOLERANCES", "OneSolution", "solve_one", "ManyGlides", "ManySolution",
           "solve_many", "solve_glides", "hermite", "ensemble", "velocity_margin", "box_margin", "margin_stop",
           "data_range_event", "ground_event", "box_events", "capture_events"]
