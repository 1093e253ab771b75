"""The command-line edge: ``glide`` and its subcommands.

:mod:`.main` builds the parser from :mod:`.commands` (species, coefficients, simulate, kinematics,
report) and :mod:`.dynamics` (equilibria, bifurcation, linearize, orbits, basins, manifolds); both import
only :mod:`.common`.
"""

from .main import build_parser, console, main

__all__ = ["build_parser", "console", "main"]
