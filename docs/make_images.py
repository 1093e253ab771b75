"""Regenerate the small README images in docs/ from glide's figures: python docs/make_images.py"""

from pathlib import Path

from matplotlib.figure import Figure

from glidecore.report import paper_figures as pf

OUT = Path(__file__).resolve().parent
#: (figure, panel or None for the composed figure, file, dpi)
IMAGES = (("1", None, "fig1.png", 60), ("5", "bii", "fig5bii.png", 80), ("6", None, "fig6.png", 60),
          ("7", "ci", "fig7ci.png", 80))

for number, panel, name, dpi in IMAGES:
    fig = pf.BUILDERS[number]()
    if panel:
        p = next(p for p in fig.panels if p.panel == panel)
        f = Figure(figsize=p.size)
        p.draw(f.add_subplot(1, 1, 1))
    else:
        rows, cols = fig.layout
        w, h = max(p.size[0] for p in fig.panels), max(p.size[1] for p in fig.panels)
        f = Figure(figsize=(w * cols, h * rows))
        axes = f.subplots(rows, cols, squeeze=False).ravel()
        for ax, p in zip(axes, fig.panels):
            p.draw(ax)
            ax.text(-0.12, 1.04, f"({p.panel})", transform=ax.transAxes, fontsize=11, fontweight="bold")
        for ax in axes[len(fig.panels):]:
            ax.set_axis_off()
    f.tight_layout()
    f.savefig(OUT / name, dpi=dpi, bbox_inches="tight")
    print(OUT / name)
