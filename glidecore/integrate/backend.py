"""The one switch between glide's compiled kernels (:mod:`glidecore.kernels`) and its Python loops.

Every integrator of the integration layer that has a compiled twin (:func:`~glidecore.integrate.dop853.solve_glides`,
:func:`~glidecore.integrate.rk4.ensemble`, the orbit shooting's flow in :mod:`glidecore.integrate.variational`,
the pitch-history fits' RK4 with sensitivities in :mod:`glidecore.integrate.rk4_sensitivity`) runs through
:func:`run`, and nothing outside glidecore/integrate/ calls a kernel's integrator
(``tests/test_package.py`` checks it). The rule, in one place:

* the kernels are allowed unless ``GLIDE_KERNELS=0`` (or no, off, false) and when there is a C compiler
  (:func:`glidecore.kernels.enabled`; a missing compiler is logged once, by the logger ``glidecore.kernels``);
* the system is in the units the kernel integrates (rescaled, eq 2.5-2.6, unless the kernel takes both), and
  with ``exact`` its coefficients are exact piecewise-polynomial tables themselves (so that the kernel evaluates
  what the Python loop evaluates, bit for bit);
* the kernel then takes the job or declines it by returning None (no tables for the model, a data range not the
  tables', a library that fails to build, logged once, sizes beyond a C int): the Python loop runs instead, with
  the same results (bit for bit or to rounding, as each kernel states).
"""

from __future__ import annotations

from .. import kernels
from ..runtime.tables import CoefficientTables

#: the units of the kernels that integrate eq 2.5-2.6 only
RESCALED = ("rescaled",)
#: the units of a kernel that integrates eq 2.3-2.4 too (the pitch-history drive)
ANY_UNITS = ("physical", "rescaled")


def allowed() -> bool:
    """Whether the kernels may run at all: ``GLIDE_KERNELS`` does not switch them off and a C compiler is there."""
    return kernels.enabled()


def compiled(system, *, units=RESCALED, exact: bool = False) -> bool:
    """Whether ``system``'s integration may run compiled: :func:`allowed`, ``system.units`` among ``units``, and
    with ``exact`` its coefficients a :class:`~glidecore.runtime.tables.CoefficientTables`."""
    if system.units not in units:
        return False
    if exact and not isinstance(system.coefficients, CoefficientTables):
        return False
    return allowed()


def run(system, kernel, python, *, units=RESCALED, exact: bool = False):
    """``kernel()`` when :func:`compiled` says so and it takes the job (a result that is not None), else
    ``python()``: the one place where glide picks its compiled or its Python loop.

    Parameters
    ----------
    system : GlideSystem
        The system integrated.
    kernel : callable
        () -> result or None: the compiled integration (a call of :mod:`glidecore.kernels`), None when the kernel
        declines the job.
    python : callable
        () -> result: the Python loop, the same algorithm.
    units : tuple of str
        The units the kernel integrates.
    exact : bool
        Whether the kernel needs the system's own tables (see :func:`compiled`).

    Returns
    -------
    object
        What ``kernel`` or ``python`` returned.
    """
    if compiled(system, units=units, exact=exact):
        out = kernel()
        if out is not None:
            return out
    return python()
