"""One trajectory by ``scipy.integrate.solve_ivp`` with named stops: :func:`solve_one` and :class:`OneSolution`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ParameterError
from .stops import Stop, StopEvent

#: the methods of :func:`solve_one`: scipy's adaptive Dormand-Prince 5(4) and 8(5,3)
METHODS = ("RK45", "DOP853")


@dataclass
class OneSolution:
    """Result of :func:`solve_one`.

    Attributes
    ----------
    sol : scipy.integrate OdeResult
        solve_ivp's own result (``t``, ``y``, ``sol`` when dense output was asked for).
    stop : Stop
        Why it ended: the stop of the first event that fired, or :attr:`Stop.TIME_LIMIT`.
    event : StopEvent or None
        The event that ended it.
    t_end : float
        Where it ended (an event's time, located by solve_ivp's root finding, or the end of the span).
    y_end : ndarray
        The state there.
    """

    sol: object
    stop: Stop
    event: StopEvent | None
    t_end: float
    y_end: np.ndarray

    #: most samples :meth:`_repr_html_` lists (the rest are counted in a note)
    HTML_ROWS = 5

    def _repr_html_(self) -> str:
        """Why and where it ended, the samples' count and time range and the first samples (what Jupyter shows).
        The units are those of the right-hand side integrated (glide's own callers: rescaled, eq 2.5-2.6)."""
        from ..io.html_repr import html_table, key_value_table, repr_block

        t = np.asarray(self.sol.t, float)
        y = np.asarray(self.sol.y, float).reshape(-1, t.size)
        about = key_value_table([("stopped", str(self.stop), ""), ("t_end", self.t_end, "time of the system"),
                                 ("y_end", np.asarray(self.y_end, float), "state of the system"),
                                 ("samples", int(t.size), ""),
                                 ("t min, max", [float(t.min()), float(t.max())] if t.size else None,
                                  "time of the system")])
        n = min(t.size, self.HTML_ROWS)
        first = html_table([("t", "")] + [(f"y[{i}]", "") for i in range(y.shape[0])],
                           [(t[k], *y[:, k]) for k in range(n)],
                           caption=f"the first {n} of {t.size} samples" if t.size > n else "the samples")
        return repr_block("One solution (solve_ivp; units of the system integrated)", about, first)


def solve_one(fun, t_span, y0, *, method: str, rtol: float, atol: float, events=(), t_eval=None,
              dense_output: bool = False) -> OneSolution:
    """Integrate y' = fun(t, y) over ``t_span`` (forward or backward) until the first of ``events`` fires.

    Parameters
    ----------
    fun : callable
        (t, y) -> dy/dt.
    t_span : (float, float)
    y0 : array_like
    method : {'RK45', 'DOP853'}
    rtol, atol : float
        solve_ivp's tolerances (see :data:`glidecore.integrate.TOLERANCES`).
    events : sequence of StopEvent
        Terminal stop conditions (:mod:`glidecore.integrate.stops`).
    t_eval, dense_output
        As in solve_ivp.

    Returns
    -------
    OneSolution

    Raises
    ------
    ParameterError
        When the integrator fails (solve_ivp's status -1), with its message.
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    events = list(events)
    sol = solve_ivp(fun, t_span, y0, method=method, rtol=rtol, atol=atol, events=[e.for_solve_ivp() for e in events]
                    or None, t_eval=t_eval, dense_output=dense_output)
    if sol.status == -1:
        raise ParameterError(f"integration failed: {sol.message}")
    if sol.status == 1:
        # terminal events only: solve_ivp records exactly the one that ended the integration
        k = next(i for i, te in enumerate(sol.t_events) if te.size)
        return OneSolution(sol, events[k].stop, events[k], float(sol.t_events[k][0]), sol.y_events[k][0])
    return OneSolution(sol, Stop.TIME_LIMIT, None, float(t_span[1]), sol.y[:, -1])
