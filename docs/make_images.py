"""Regenerate the small README images in docs/ from glide's figures: python docs/make_images.py"""

from pathlib import Path

from glidecore.io.legends import settle_legends
from glidecore.report import paper_figures as pf
from glidecore.report.figure_set import composed_figure, panel_figure

OUT = Path(__file__).resolve().parent
#: (figure, panel or None for the composed figure, file, dpi)
IMAGES = (("1", None, "fig1.png", 60), ("5", "bii", "fig5bii.png", 80), ("6", None, "fig6.png", 60),
          ("7", "ci", "fig7ci.png", 80))

for number, panel, name, dpi in IMAGES:
    fig = pf.BUILDERS[number]()
    if panel:
        f = panel_figure(next(p for p in fig.panels if p.panel == panel))
    else:
        f = composed_figure(fig, title=False)
    settle_legends(f)  # as every saver of glide's figures does: no legend over data
    f.savefig(OUT / name, dpi=dpi, bbox_inches="tight")
    print(OUT / name)
