"""Benchmark 10: the compiled kernels (glidecore.kernels) against the Python loops they replace, in the same run.

Each workload runs twice in this process, with ``GLIDE_KERNELS=0`` (the Python loops, the baseline) and with the
kernels (a species' library is built once per machine, ~0.2 s, and then taken from the cache), and the results
are compared:

* a pitch history (trial 54: the RK4 glide of the fits; bit for bit);
* the periodic-orbit branches of the kinematic squirrel (both Hopf points) and the sugar glider (the orbit
  solver's variational system; orbits to the shooting tolerance);
* the slider's basins of the snake (all its frames in one RK4 ensemble; the same outcomes);
* one velocity polar diagram per species at pitch 0.05 rad (its paths and manifold branches by the DOP853
  kernel; its as_dict compared: the same statuses, ends to rounding, everything else identical), each the best
  of three runs.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _both(fn, repeat: int = 1):
    """fn() with GLIDE_KERNELS=0 and with the kernels: (python_s, kernel_s, python result, kernel result), each time
    the best of ``repeat`` runs (with repeat > 1 the first run's warming up, a species' fit or a kernel build, is
    not counted)."""
    old = os.environ.get("GLIDE_KERNELS")
    times = {}
    try:
        for on in ("0", "1"):
            os.environ["GLIDE_KERNELS"] = on
            runs = [_timed(fn) for _ in range(repeat)]  # (a species' first kernel build, ~0.2 s once per machine,
            times[on] = (min(t for t, _ in runs), runs[-1][1])  # counts when repeat is 1)
    finally:
        if old is None:
            os.environ.pop("GLIDE_KERNELS", None)
        else:
            os.environ["GLIDE_KERNELS"] = old
    return times["0"][0], times["1"][0], times["0"][1], times["1"][1]


#: the species of the VPD item (pitch 0.05 rad, no orbits, no trial)
VPD_SPECIES = ("snake", "squirrel", "sugar_glider", "chukar", "flying_fish", "dragonfly", "kinematic_squirrel")
VPD_PITCH = 0.05


def _vpd_difference(a: dict, b: dict) -> dict:
    """How two VPDs' as_dict (Python loop, kernel) differ: whether every key not drawn from DOP853 paths is identical,
    the statuses the same, and the largest difference of the ends of trajectories and manifold branches (rescaled
    velocity) and of the end times."""
    drawn = ("trajectories", "trajectory_ends", "manifolds", "terminal")
    def curves(d):
        return d["trajectories"] + [c for m in d["manifolds"] for c in m["stable"] + m["unstable"]]

    ca, cb = curves(a), curves(b)
    same = ({k: v for k, v in a.items() if k not in drawn} == {k: v for k, v in b.items() if k not in drawn}
            and len(ca) == len(cb) and all(x[0] == y[0] for x, y in zip(ca, cb)))
    return {"identical_otherwise": same,
            "same_statuses": [e["status"] for e in a["trajectory_ends"]] == [e["status"] for e in b["trajectory_ends"]],
            "max_end_difference": max((float(np.max(np.abs(np.subtract(x[-1], y[-1])))) for x, y in zip(ca, cb)),
                                      default=0.0),
            "max_end_time_difference": max((abs(x["t"] - y["t"]) for x, y in zip(a["trajectory_ends"],
                                                                                b["trajectory_ends"])), default=0.0)}


def bench_kernels(quick: bool = False) -> dict:
    import glidecore
    from glidecore import kernels
    from glidecore.analysis.basins import basins_at_pitches, launch_grid
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.analysis.orbits import continue_orbits
    from glidecore.analysis.pitch_history import pitch_history
    from glidecore.report.slider import BASIN_VX, BASIN_VZ, slider_pitches
    from glidecore.species import coefficients_of

    if not kernels.enabled():
        print("   no C compiler: the kernels cannot be measured", flush=True)
        return {"available": False}
    out = {"available": True}

    def history():
        d = pitch_history(54).as_dict()
        d["method"].pop("seconds", None)
        return d

    slow, fast, a, b = _both(history)
    out["pitch_history_54"] = {"python_s": slow, "kernel_s": fast, "ratio": slow / fast, "identical": a == b}

    for sid in ("sugar_glider",) if quick else ("kinematic_squirrel", "sugar_glider"):
        c = coefficients_of(sid)
        hopf = sorted(critical_points(c).hopf, key=lambda h: h.pitch)[:2]
        slow, fast, a, b = _both(lambda: [continue_orbits(c, h) for h in hopf])
        err = max(max(abs(x.period - y.period), abs(x.pitch - y.pitch), abs(x.s - y.s),
                      float(np.max(np.abs(np.asarray(x.x0) - np.asarray(y.x0)))))
                  for p, q in zip(a, b) for x, y in zip(p.orbits, q.orbits))
        out[f"orbits_{sid}"] = {"python_s": slow, "kernel_s": fast, "ratio": slow / fast,
                                "orbits": [len(p.orbits) for p in b], "max_difference": err,
                                "same_count": [len(p.orbits) for p in a] == [len(p.orbits) for p in b]}

    c = coefficients_of("snake")
    rad = [math.radians(p) for p in slider_pitches(critical_points(c), ())]
    vx, vz = launch_grid(BASIN_VX, BASIN_VZ)
    slow, fast, a, b = _both(lambda: basins_at_pitches(c, rad, vx, vz))
    out["slider_basins_snake"] = {"python_s": slow, "kernel_s": fast, "ratio": slow / fast, "frames": len(rad),
                                  "same_outcomes": all(np.array_equal(x.outcome, y.outcome) for x, y in zip(a, b))}
    for sid in VPD_SPECIES[:2] if quick else VPD_SPECIES:
        slow, fast, a, b = _both(lambda: glidecore.velocity_polar_diagram(sid, VPD_PITCH, orbits=False, trial=False),
                                 repeat=3)
        out[f"vpd_{sid}"] = {"python_s": slow, "kernel_s": fast, "ratio": slow / fast,
                             **_vpd_difference(a.as_dict(), b.as_dict())}
    for k, v in out.items():
        if isinstance(v, dict):
            extra = {kk: vv for kk, vv in v.items() if kk not in ("python_s", "kernel_s", "ratio")}
            print(f"   {k}: Python {v['python_s']:.3g} s, kernel {v['kernel_s']:.3g} s: {v['ratio']:.1f}x; {extra}",
                  flush=True)
    return out
