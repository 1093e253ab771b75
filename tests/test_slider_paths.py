"""The slider frames' compact SVG path data (issue 34, lighter pages): decoded by an independent reader of
the SVG path grammar, every vertex lies within 0.05 px of its point, with no drift along a long path."""

import re

import numpy as np
import pytest

from glidecore.report.slider import path_data

NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)")


def decode(d: str):
    """The vertices of 'M x y l dx dy dx dy ... [Z]' (SVG 1.1 path grammar, only M and l)."""
    assert d.startswith("M") and d.count("M") == 1 and set(re.sub(NUMBER, "", d)) <= set("Ml Z")
    head, _, tail = d.rstrip("Z").partition("l")
    x, y = (float(v) for v in NUMBER.findall(head[1:]))
    pts = [(x, y)]
    nums = [float(v) for v in NUMBER.findall(tail)]
    assert len(nums) % 2 == 0
    for dx, dy in zip(nums[::2], nums[1::2]):
        x, y = x + dx, y + dy
        pts.append((x, y))
    return np.array(pts)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_long_random_path_decodes_to_its_points_without_drift(seed):
    rng = np.random.default_rng(seed)
    x = 200 + np.cumsum(rng.normal(0, 3, 5000))  # negative, tiny and whole steps; far from the start
    y = np.cumsum(rng.normal(0, 3, 5000)) - 50
    x[10:13] = x[10]  # a repeated vertex is dropped
    y[10:13] = y[10]
    got = decode(path_data(x, y))
    keep = np.ones(x.size, bool)
    keep[11:13] = False
    want = np.column_stack([x, y])[keep]
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) <= 0.05 + 1e-9


def test_exact_tenths_negative_numbers_and_closing():
    d = path_data([0.0, 1.0, 0.7, -0.3, -12.0], [5.0, 5.0, 4.9, 4.9, 0.0], close=True)
    assert d == "M0 5l1 0-.3-.1-1 0-11.7-4.9Z"
    assert np.allclose(decode(d), [[0, 5], [1, 5], [0.7, 4.9], [-0.3, 4.9], [-12, 0]], atol=1e-12)
    assert path_data([3.04], [7.0]) == "M3 7"  # one point: a move alone
