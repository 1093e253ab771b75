"""
Figure 5: velocity polar diagrams of the six gliders
====================================================

Two pitches for each species (the paper's), each diagram with the trajectories from the border of the box
and the take-off region, the equilibria and their types, the saddle manifolds, the vz nullcline, the
low-acceleration region ``|a| < 0.1 g`` and the wedge outside the data. Panel (bii), the snake at 5 deg,
carries the 2nd- and 3rd-order approximations of the unstable manifold in an inset.
"""

import textwrap

from glidecore.report.figure_set import composed_figure
from glidecore.report.paper_figures import BUILDERS

fig5 = BUILDERS["5"]()
for panel in fig5.panels:  # each caption wrapped, so that it reads without scrolling
    print(textwrap.fill(f"({panel.panel}) {panel.caption}", width=70, subsequent_indent="    "))

# %%
# One figure per glider, its two pitches side by side (the whole 3 x 4 composite, ``glide figures --only 5``,
# is too wide to read on a page). In panel (fii) the flying fish's stable node lies beyond vx = 1.25, so its
# box is wider than the paper's; it is drawn in the same square as the others, with its scales marked.

figures = []
for k in range(0, len(fig5.panels), 2):
    pair = fig5.panels[k:k + 2]
    f = composed_figure(fig5, pair, title=False)
    name = f.axes[0].get_title().rsplit(", pitch", 1)[0]
    f.suptitle(f"Figure 5 ({pair[0].panel[0]}): {name}", fontsize=11)
    f.tight_layout(rect=(0, 0, 1, 0.95))
    figures.append(f)
