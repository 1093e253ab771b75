"""The integrators' tolerances, in one place: (rtol, atol) by use.

Why each: a single glide (RK45, :func:`glidecore.simulate`, and the FMUs' float DP5(4)) at rtol 1e-10 is within
~1e-9 of a much tighter run; DOP853's error estimate is too optimistic where a trajectory crosses a C2 knot of the
coefficient splines (at rtol 1e-10 it lets 5e-7 through), so the paths of a velocity polar diagram and the
manifold branches run at 1e-12; the orbit solver's flow (state, monodromy and pitch sensitivity together) at 1e-11
keeps Newton's residual below its 1e-10 tolerance; the report's slider frames are drawn at 1e-9 (a pixel is
~3e-3 in velocity).
"""

#: (rtol, atol) by use
TOLERANCES = {
    "glide": (1e-10, 1e-12),
    "fmu": (1e-10, 1e-12),
    "paths": (1e-12, 1e-14),
    "manifolds": (1e-12, 1e-14),
    "orbits": (1e-11, 1e-13),
    "slider": (1e-9, 1e-12),
    "many": (1e-10, 1e-12),
}
