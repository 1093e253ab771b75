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

    def _many_html(self, title: str, about: list) -> str:
        """The ``_repr_html_`` of a result of many glides: ``about`` (quantity, value, unit) rows first, then the
        number of glides, the range of their end times (rescaled) and a table of the glides per stop (only the
        stops that occurred): a summary of any number of glides, never one row per glide."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        counts = [(stop, n) for stop, n in self.counts().items() if n]
        t_end = np.asarray(self.t_end, float)
        rows = about + [("glides", len(self), ""),
                        ("end time min, max", [float(t_end.min()), float(t_end.max())] if t_end.size else None,
                         "rescaled time")]
        return repr_block(title, key_value_table(rows),
                          html_table([("stopped", ""), ("glides", "")], counts, caption="how the glides ended"))

    def _repr_html_(self) -> str:
        """The glides per stop and the range of their end times, rescaled (what Jupyter shows); the subclasses
        add how they were integrated."""
        return self._many_html(f"{type(self).__name__}: many glides (rescaled units)", [])
