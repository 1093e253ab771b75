"""Shared pieces of the reports' matplotlib figures (object API only).

Figures are :class:`matplotlib.figure.Figure` objects rendered by their own
Agg canvas: nothing in the report package imports pyplot or selects a
backend, so importing glidecore never changes the matplotlib state of the
program that uses it.
"""

from __future__ import annotations

from ..io.output import figure_png

#: colours of the equilibrium types in bifurcation diagrams: cool = attracting, warm = repelling (paper fig 6)
TYPE_COLOURS = {"stable node": "tab:blue", "stable focus": "tab:cyan", "unstable node": "tab:red",
                "unstable focus": "tab:orange", "saddle": "tab:purple"}

__all__ = ["TYPE_COLOURS", "figure_png"]
