"""The page figures' lighter SVG (issue 34): compact_svg keeps every coordinate of a matplotlib figure within
0.005 pt, every command but the implicit line-tos, and everything that is not path data or a marker place."""

import io
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib import rc_context
from matplotlib.figure import Figure

from glidecore.report.svg_compact import DECIMALS, compact_svg

NUM = re.compile(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
SVG = "{http://www.w3.org/2000/svg}"


def figure_svg() -> str:
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    t = np.linspace(0, 7, 400)
    ax.plot(t, np.sin(t) * 1e-3, "-", t[::40], np.cos(t[::40]), "o")  # lines, markers (<use>), tiny numbers
    ax.fill_between(t, -1, np.sin(t) - 1, alpha=0.3)
    ax.set_xlabel("pitch (deg)")
    ax.set_title("a title")
    buf = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": "t"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def commands(d):
    return re.findall(r"[A-Za-z]", d)


def test_coordinates_commands_and_the_rest_are_kept():
    before = figure_svg()
    after = compact_svg(before)
    assert len(after) < 0.8 * len(before)
    a, b = ET.fromstring(before.encode()), ET.fromstring(after.encode())  # still well-formed XML
    meta = {id(x) for m in a.iter(SVG + "metadata") for x in m.iter()}
    ea = [e for e in a.iter() if id(e) not in meta]
    eb = list(b.iter())
    assert [e.tag for e in ea] == [e.tag for e in eb] and not list(b.iter(SVG + "metadata"))
    paths = uses = 0
    for x, y in zip(ea, eb):
        assert (x.text or "").strip() == (y.text or "").strip()
        for k in set(x.attrib) | set(y.attrib):
            if (x.tag == SVG + "path" and k == "d") or (x.tag == SVG + "use" and k in ("x", "y")):
                u = np.array([float(v) for v in NUM.findall(x.attrib[k])])
                w = np.array([float(v) for v in NUM.findall(y.attrib[k])])
                assert u.shape == w.shape and np.max(np.abs(u - w), initial=0) <= 0.5 * 10 ** -DECIMALS + 1e-12
                if k == "d":  # only a line-to after a move-to or line-to is dropped
                    ca, kept = commands(x.attrib[k]), []
                    for i, c in enumerate(ca):
                        if not (c == "L" and i and ca[i - 1] in "ML"):
                            kept.append(c)
                    assert commands(y.attrib[k]) == kept
                    paths += 1
                else:
                    uses += 1
            else:
                assert x.attrib.get(k) == y.attrib.get(k), k
    assert paths > 10 and uses >= 10


@pytest.mark.parametrize("text, want", [("M 1.004 -0.004 L 2 3 L 4 5 Z", "M 1 0 2 3 4 5 Z"),
                                        ("M 0 0 L 1e-05 2.3456 M 3 3 L 4 4", "M 0 0 0 2.35 M 3 3 4 4"),
                                        ("M 0 0 C 1 1 2 2 3 3 L 4 4", "M 0 0 C 1 1 2 2 3 3 L 4 4")])
def test_path_data(text, want):
    assert compact_svg(f'<svg><path d="{text}"/></svg>') == f'<svg><path d="{want}"/></svg>'
