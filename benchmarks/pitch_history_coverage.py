"""The pitch-history coverage study (issue 29): how often the "95 %" band of ``glide pitch-history`` covers a
known pitch, and how close the fitted history comes to it.

Glides are flown by :func:`glidecore.analysis.pitch_history.synthetic_glide` with a known theta(t), sampled like
the film (125 Hz, 2 s) with 1, 4 and 16 times the film's position noise, and analysed by
:func:`~glidecore.analysis.pitch_history.pitch_history`. Truths: a constant, a ramp, sines of 0.5 and 2 Hz, a step
and random smooth histories (sums of three sines of 0.2-1 Hz with random phases). Curve mismatch: glides flown
with one fit of a species' points and analysed with another (the wind-tunnel squirrel's points fitted by an
interpolating spline, analysed with the species' own smoothed fit), and glides flown with the kinematic
squirrel's curves scaled by a few percent and analysed with the unscaled ones.

Coverage and RMS error are taken on the samples more than :data:`EDGE_S` from the first and last sample (and,
for the step, more than 0.3 s from the step). ``python -m benchmarks.pitch_history_coverage`` prints the table of
docs/guide/pitch-history.md; ``tests/test_pitch_history_coverage.py`` holds the thresholds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

DEG = 180.0 / math.pi
#: samples this close to either end of the glide (s) are left out of the coverage and the RMS error
EDGE_S = 0.25
#: noise levels: multiples of the film's position noise
FACTORS = (1, 4, 16)


def _d(x):
    return math.radians(x)


def random_smooth(seed: int):
    """A random smooth pitch history (rad): 1 deg plus three sines of 0.2-1 Hz, amplitudes 0.5-1.5 deg, random
    phases (seeded)."""
    rng = np.random.default_rng(1000 + seed)
    f = rng.uniform(0.2, 1.0, 3)
    a = rng.uniform(0.5, 1.5, 3)
    p = rng.uniform(0.0, 2 * math.pi, 3)
    return lambda t: _d(1.0 + float(np.sum(a * np.sin(2 * math.pi * f * t + p))))


#: the truths (pitch in rad of the time in s since the first sample); ``smooth``: held to the coverage target
TRUTHS = {
    "constant": (lambda t: _d(2.0), True),
    "ramp": (lambda t: _d(-2.0 + 3.0 * t), True),
    "sine 0.5 Hz": (lambda t: _d(1.0 + 3.0 * math.sin(2 * math.pi * 0.5 * t)), True),
    "sine 2 Hz": (lambda t: _d(1.0 + 3.0 * math.sin(2 * math.pi * 2.0 * t)), True),
    "step": (lambda t: _d(0.0 if t < 1.0 else 4.0), False),
    "random 1": (random_smooth(1), True),
    "random 2": (random_smooth(2), True),
}


@dataclass(frozen=True)
class Case:
    """One glide of the study: its truth, noise level, the curves it is flown with and those it is analysed with
    (``fly``/``fit``: a species id, or ``'squirrel interpolated'``, or ``'kinematic_squirrel perturbed'``)."""

    truth: str
    factor: float
    fly: str = "kinematic_squirrel"
    fit: str = "kinematic_squirrel"
    seed: int = 1

    @property
    def mismatch(self) -> bool:
        return self.fly != self.fit

    @property
    def name(self) -> str:
        m = "" if not self.mismatch else f", flown with {self.fly}, analysed with {self.fit}"
        return f"{self.truth}, noise x {self.factor:g}{m}"


def curves(name: str):
    """The coefficient model a study glide is flown or analysed with."""
    from dataclasses import replace

    from glidecore.aero.fitting import build_model
    from glidecore.aero.transform import TransformedCoefficients
    from glidecore.io.datadir import resolve_data_dir
    from glidecore.species import get_species

    if name == "squirrel interpolated":
        sp = get_species("squirrel")
        return build_model(replace(sp.recipe, smoothing="interpolate"), resolve_data_dir(),
                           name="squirrel (interpolating fit)")
    if name == "kinematic_squirrel perturbed":
        # lift 3 % up, drag 3 % down, the curves moved by 0.3 deg: a few percent off the analysis' curves
        return TransformedCoefficients(get_species("kinematic_squirrel").coefficients(), 1.03, 0.97, _d(0.3))
    return get_species(name).coefficients()


#: the study: every truth at every noise level with the same curves, and the mismatches
SAME = [Case(t, f) for t in TRUTHS for f in FACTORS]
MISMATCH = [Case(t, f, "squirrel interpolated", "squirrel") for t in ("constant", "ramp", "sine 0.5 Hz")
            for f in (1, 4)] \
    + [Case(t, f, "kinematic_squirrel perturbed", "kinematic_squirrel") for t in ("constant", "ramp", "random 2")
       for f in (1, 4)]
CASES = SAME + MISMATCH

_NOISE = []


def film_noise():
    from glidecore.analysis import pitch_history as ph

    if not _NOISE:
        _NOISE.append(ph.film_noise())
    return _NOISE[0]


def run_case(case: Case, **kwargs) -> dict:
    """Fly, analyse and score one :class:`Case`: coverage of the 95 % band, RMS error (deg), time (s), and what
    the analysis says about its own reliability."""
    from glidecore.analysis import pitch_history as ph

    f, _ = TRUTHS[case.truth]
    tr = ph.synthetic_glide(f, species=curves(case.fly), noise=film_noise(), factor=case.factor, seed=case.seed)
    t0, c0 = time.perf_counter(), time.process_time()
    h = ph.pitch_history(tr, curves(case.fit), **kwargs)
    sec, cpu = time.perf_counter() - t0, time.process_time() - c0
    tau = tr.t - tr.t[0]
    truth = np.array([f(t) for t in tau])
    core = (tau > EDGE_S) & (tau < tr.duration - EDGE_S)
    if case.truth == "step":
        core &= np.abs(tau - 1.0) > 0.3
    lo, hi = h.band()
    inside = (truth >= lo) & (truth <= hi)
    err = (h.theta - truth)[core]
    fit = getattr(h, "fit_check", None)
    return {"case": case, "coverage": float(np.mean(inside[core])), "rms_deg": float(np.sqrt(np.mean(err ** 2)) * DEG),
            "max_err_deg": float(np.max(np.abs(err)) * DEG),
            "band_halfwidth_deg": float(np.median((hi - lo)[core]) * 0.5 * DEG), "kappa2": float(h.kappa2),
            "seconds": sec, "cpu_seconds": cpu, "max_rate_deg_s": float(h.effort.max_rate_deg_s),
            "reliable": None if fit is None else bool(fit.reliable),
            "verdict": None if fit is None else fit.line(), "history": h}


def study(cases=CASES, **kwargs) -> list[dict]:
    return [run_case(c, **kwargs) for c in cases]


def markdown_table(rows: list[dict]) -> str:
    """The docs' coverage table."""
    out = ["| truth | curves | noise | coverage | RMS error (deg) | band half-width (deg) | kappa^2 | fit verdict |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["case"]
        cur = "same" if not c.mismatch else ("interpolating / smoothed fit" if c.fly == "squirrel interpolated"
                                            else "perturbed 3 % / 0.3 deg")
        verdict = "" if r["reliable"] is None else ("reliable" if r["reliable"] else "**unreliable**")
        out.append(f"| {c.truth} | {cur} | x {c.factor:g} | {100 * r['coverage']:.0f} % | {r['rms_deg']:.3f} | "
                   f"{r['band_halfwidth_deg']:.3f} | {r['kappa2']:.3g} | {verdict} |")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover - the study as a script
    import sys

    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    kw = {"knot_spacing": float(sys.argv[2])} if len(sys.argv) > 2 else {}
    cases = {"same": SAME, "mismatch": MISMATCH}.get(which, CASES)
    rows = []
    for c in cases:
        r = run_case(c, **kw)
        rows.append(r)
        pw = r["history"].pointwise
        print(f"{c.name:<75} pw {np.median(pw.residual):.3g} cov {100 * r['coverage']:5.1f} %  "
              f"rms {r['rms_deg']:.4f}  max {r['max_err_deg']:.3f}  "
              f"half {r['band_halfwidth_deg']:.3f}  k2 {r['kappa2']:.3g}  rate {r['max_rate_deg_s']:.1f}  "
              f"{r['seconds']:.1f} s (cpu {r['cpu_seconds']:.1f} s)  {r['verdict'] or ''}",
              flush=True)
    print(markdown_table(rows))
    print(f"time per fit: median {np.median([r['seconds'] for r in rows]):.1f} s, max "
          f"{max(r['seconds'] for r in rows):.1f} s; processor time median "
          f"{np.median([r['cpu_seconds'] for r in rows]):.1f} s, max {max(r['cpu_seconds'] for r in rows):.1f} s")
