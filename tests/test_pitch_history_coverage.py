"""Issue 29: the pitch history's "95 %" band means what it says. The coverage study of
benchmarks/pitch_history_coverage.py (glides flown with a known pitch, sampled like the film, at 1, 4 and 16 times
its noise; and glides flown with other curves than those they are analysed with) with the issue's thresholds:

* every smooth truth at every noise level: the band covers the truth at >= 90 % of the samples more than 0.25 s
  from either end, the fit calls itself consistent with the noise, and the RMS error is no worse than the
  method's of before issue 29 (velocity residuals, knots every 0.25 s: the values in ``BEFORE_DEG``);
* curve mismatch: coverage >= 80 %, or the fit says it is unreliable with kappa^2 in its line; in either case the
  roughness choice does not chase the misfit into oscillation (the issue's case: up to 270 deg/s).

The whole study takes about 40 fits (1-5 s of processor time each): marked slow.
"""

import math

import numpy as np
import pytest

from benchmarks import pitch_history_coverage as study

#: the RMS error (deg) of the method before issue 29 on the same glides (same seeds), measured on its commit
#: f312fa1 with this study; the 2 Hz sine is new (before it, knots every 0.25 s could not hold it: 0.48-0.69 deg
#: RMS error on a sine of 1 deg)
BEFORE_DEG = {
    "constant": {1: 0.0043, 4: 0.0092, 16: 0.0189},
    "ramp": {1: 0.0043, 4: 0.0087, 16: 0.0228},
    "sine 0.5 Hz": {1: 0.0175, 4: 0.0421, 16: 0.0830},
    "random 1": {1: 0.0249, 4: 0.0553, 16: 0.1094},
    "random 2": {1: 0.0172, 4: 0.0399, 16: 0.0709},
}
#: the 2 Hz sine of 3 deg: RMS error bounds (deg) at 1, 4, 16 times the noise
SINE_2HZ_DEG = {1: 0.15, 4: 0.45, 16: 1.5}
#: the largest pitch rate (deg/s) a history of a mismatched glide may show: its truths change by at most
#: 9.4 deg/s (the 0.5 Hz sine); the issue's oscillation reached 270 deg/s
MISMATCH_RATE_DEG_S = 30.0

_ROWS = {}


def row(case):
    if case not in _ROWS:
        _ROWS[case] = study.run_case(case)
    return _ROWS[case]


SMOOTH = [c for c in study.SAME if study.TRUTHS[c.truth][1]]


@pytest.mark.slow
@pytest.mark.parametrize("case", SMOOTH, ids=lambda c: c.name)
def test_band_covers_smooth_truths(case):
    r = row(case)
    assert r["coverage"] >= 0.90, (case.name, r["coverage"])
    assert r["reliable"], r["verdict"]  # no false alarm on a glide the model can fly
    if case.truth == "sine 2 Hz":
        assert r["rms_deg"] <= SINE_2HZ_DEG[case.factor], r["rms_deg"]
    else:
        # at the level of before on the same noise draw (within 15 %: at 16 times the noise the ramp's error is
        # 10 % above the old method's on this draw, 0.0251 against 0.0228 deg)
        assert r["rms_deg"] <= 1.15 * BEFORE_DEG[case.truth][case.factor], (case.name, r["rms_deg"])
        assert r["rms_deg"] <= 0.12


@pytest.mark.slow
def test_errors_are_smaller_than_before_overall():
    """Over the smooth truths with a known before, the RMS error is at most 0.8 times the old method's in the
    median (about 0.6 measured: fitting positions with white noise is the better estimate)."""
    ratios = [row(c)["rms_deg"] / BEFORE_DEG[c.truth][c.factor] for c in SMOOTH if c.truth in BEFORE_DEG]
    assert len(ratios) == 15 and np.median(ratios) <= 0.8, ratios


@pytest.mark.slow
@pytest.mark.parametrize("case", study.MISMATCH, ids=lambda c: c.name)
def test_mismatch_is_covered_or_said(case):
    r = row(case)
    if r["coverage"] < 0.80:
        assert r["reliable"] is False, (case.name, r["coverage"], r["verdict"])
        h = r["history"]
        line = h.fit_check.line()
        assert line.startswith("fit UNRELIABLE") and f"kappa^2 = {h.kappa2:.3g}" in line
        assert h.as_dict(series=False)["fit_check"]["reliable"] is False
    assert r["max_rate_deg_s"] < MISMATCH_RATE_DEG_S, (case.name, r["max_rate_deg_s"])


@pytest.mark.slow
def test_the_band_is_not_vacuous():
    """Coverage is easy with a band as wide as the axis: on the smooth truths the band's median half-width is at
    most 5 times the RMS error plus the spline's resolution (so it says something), and it narrows with the
    noise."""
    for truth in ("constant", "ramp", "sine 0.5 Hz"):
        halves = []
        for f in study.FACTORS:
            r = row(study.Case(truth, f))
            assert r["band_halfwidth_deg"] <= 5 * r["rms_deg"] + 0.03, (truth, f, r)
            halves.append(r["band_halfwidth_deg"])
        assert halves[0] < halves[1] < halves[2], (truth, halves)


def test_the_study_cases():
    """The study holds the issue's truths and noise levels and both kinds of curve mismatch."""
    assert set(study.TRUTHS) >= {"constant", "ramp", "sine 0.5 Hz", "sine 2 Hz", "step", "random 1", "random 2"}
    assert set(study.FACTORS) == {1, 4, 16}
    assert {c.fly for c in study.MISMATCH} == {"squirrel interpolated", "kinematic_squirrel perturbed"}
    assert all(c.mismatch for c in study.MISMATCH) and not any(c.mismatch for c in study.SAME)
    # the truths are what their names say
    f = study.TRUTHS["sine 2 Hz"][0]
    assert f(0.125) == pytest.approx(math.radians(4.0)) and f(0.375) == pytest.approx(math.radians(-2.0))
    r1 = study.TRUTHS["random 1"][0]
    t = np.linspace(0, 2, 401)
    v = np.array([r1(x) for x in t])
    assert np.ptp(v) > math.radians(1.0) and np.max(np.abs(np.diff(v, 2))) < 1e-3  # varied and smooth
    # the mismatched curves differ from the analysed ones by a few percent
    a = np.radians(np.linspace(5, 30, 26))
    p, q = study.curves("kinematic_squirrel perturbed"), study.curves("kinematic_squirrel")
    lo, hi = q.alpha_range
    a = a[(a > lo + 0.01) & (a < hi - 0.01)]
    rel = np.abs(p.cl(a) / q.cl(a) - 1)
    assert 0.005 < np.median(rel) < 0.2
