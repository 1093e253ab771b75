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



def plain(text) -> str:
    """User text (a species' name, a trial's label) for a matplotlib label, shown as written: ``$`` escaped, so
    that mathtext never parses it (a name holding ``$\\frac$`` made a species' report fail with a ValueError)."""
    return str(text).replace("$", "\\$")


__all__ = ["TYPE_COLOURS", "figure_png", "plain"]
