"""One result type for many glides integrated together: :class:`ManyGlides`.

Every integrator of many glides returns a :class:`ManyGlides` with the same vocabulary: per glide a
:class:`~glidecore.integrate.stops.Stop` (``status``), its end time (``t_end``) and end velocity
(``vx_end``, ``vz_end``), its samples (:meth:`ManyGlides.path`) and the counts of every stop
(:meth:`ManyGlides.counts`). It is stored in one of two ways, chosen by the method:

* :class:`glidecore.trajectories.Paths` (adaptive DOP853, :func:`glidecore.trajectories.integrate_paths`):
  each glide's own accepted steps, a list of arrays per glide, with the accelerations there (for exact
  drawing between the steps);
* :class:`glidecore.trajectories.Ensemble` (fixed-step RK4, :func:`glidecore.trajectories.integrate_many`):
  one common time grid, an (n_out, n) array per velocity component, NaN after a glide stopped, for
  thousands of launches.

One glide's result is :class:`glidecore.simulation.GlideResult` (same :class:`Stop` vocabulary). The solvers'
own outputs (:class:`~glidecore.integrate.dop853.ManySolution`, :class:`~glidecore.integrate.one.OneSolution`)
are general d-dimensional states below the glide level, from which these are made.

Units: rescaled (eq 2.5-2.6): times in T, velocities in V.
"""

from __future__ import annotations

import numpy as np

from .stops import Stop


class ManyGlides:
    """What every result of many glides has, however its samples are stored (rescaled units).

    Attributes (in every subclass): ``status`` (per glide, a :class:`Stop`), ``t_end`` (per glide, the time
    it ended: its stop, or the time limit), ``vx_end``, ``vz_end`` (per glide, the velocity there). Methods:
    ``len()``, :meth:`path` (the samples of one glide), :meth:`counts` (glides per stop), :meth:`ended`
    (the glides that ended one way).
    """

    status: np.ndarray

    def __len__(self) -> int:
        return len(self.status)

    def path(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, vx, vz) of glide ``k``: its stored samples from the launch to its end."""
        raise NotImplementedError

    def counts(self) -> dict[str, int]:
        """How many glides ended each way, every :class:`Stop` in its order (zeros included)."""
        return {str(s): int(np.count_nonzero(self.status == s)) for s in Stop}

    def ended(self, stop) -> np.ndarray:
        """Indices of the glides that ended with ``stop`` (a :class:`Stop` or its word)."""
        return np.flatnonzero(self.status == Stop(stop))
