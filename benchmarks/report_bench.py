"""Benchmark 7: the species reports (``glide report``), cold and warm, and the slider's batched basins.

* every species from a cold cache (an empty ``GLIDE_CACHE``: page data and FMUs are built), ``jobs`` worker
  processes, then again from the warm cache (only rendering);
* the baseline of the parallel build: the same four species built serially (jobs = 1) and with ``jobs``
  workers, each from its own cold cache;
* the slider's basin fractions of one species at all its frames: ``basins_at_pitches`` (all pitches in one
  RK4 ensemble) against ``basins`` called at each pitch; the outcomes must be identical.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time

import numpy as np

SUBSET = ("squirrel", "sugar_glider", "chukar", "squirrel_trial_22")


def _timed_build(species, jobs):
    from glidecore.report import build_reports

    old = os.environ.get("GLIDE_CACHE")
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        os.environ["GLIDE_CACHE"] = cache
        try:
            t0 = time.perf_counter()
            build_reports(out, species=species, jobs=jobs, progress=False)
            cold = time.perf_counter() - t0
            t0 = time.perf_counter()
            build_reports(out, species=species, jobs=jobs, progress=False)
            warm = time.perf_counter() - t0
            sizes = [os.path.getsize(os.path.join(out, f)) for f in os.listdir(out) if f.endswith(".html")]
            with open(os.path.join(out, "species.json")) as f:
                stages = profile(json.load(f))
        finally:
            if old is None:
                os.environ.pop("GLIDE_CACHE", None)
            else:
                os.environ["GLIDE_CACHE"] = old
    return cold, warm, max(sizes), stages


def profile(summaries) -> dict:
    """Seconds per section of the pages (summed over species, each in its own worker) and the slowest species,
    from a report's species.json."""
    by_stage, by_species = {}, {}
    for s in summaries:
        for k, v in (s.get("seconds") or {}).items():
            by_stage[k] = by_stage.get(k, 0.0) + v
        if s.get("seconds_total") is not None:
            by_species[s["id"]] = s["seconds_total"]
    top = dict(sorted(by_species.items(), key=lambda kv: -kv[1])[:8])
    return {"stages_s": dict(sorted(by_stage.items(), key=lambda kv: -kv[1])), "slowest_species_s": top,
            "cpu_s": sum(by_species.values())}


def bench_basins(sid="squirrel"):
    from glidecore.analysis.basins import basins, basins_at_pitches, launch_grid
    from glidecore.analysis.bifurcation import critical_points
    from glidecore.report.slider import BASIN_VX, BASIN_VZ, slider_pitches
    from glidecore.species import coefficients_of

    c = coefficients_of(sid)
    rad = [math.radians(p) for p in slider_pitches(critical_points(c), (0.0, 2.0))]
    vx, vz = launch_grid(BASIN_VX, BASIN_VZ)
    t0 = time.perf_counter()
    batched = basins_at_pitches(c, rad, vx, vz)
    t_b = time.perf_counter() - t0
    t0 = time.perf_counter()
    loop = [basins(c, p, vx, vz) for p in rad]
    t_l = time.perf_counter() - t0
    same = all(np.array_equal(a.outcome, b.outcome) for a, b in zip(batched, loop))
    return {"species": sid, "frames": len(rad), "batched_s": t_b, "loop_s": t_l, "ratio": t_l / t_b,
            "identical": same}


def bench_reports(jobs: int = 2, full: bool = True) -> dict:
    from glidecore.species import REGISTRY

    out = {}
    if full:
        cold, warm, biggest, stages = _timed_build(list(REGISTRY), jobs)
        out["all"] = {"species": len(REGISTRY), "jobs": jobs, "cold_s": cold, "warm_s": warm,
                      "largest_page_MB": biggest / 1e6, "profile": stages}
        print(f"   all {len(REGISTRY)} species, {jobs} workers: cold cache {cold:.0f} s (aim 60 s), warm "
              f"{warm:.1f} s; largest page {biggest / 1e6:.1f} MB", flush=True)
        print("   by section (s, summed over species): " + ", ".join(f"{k} {v:.0f}" for k, v in
                                                              stages["stages_s"].items()), flush=True)
        print("   slowest species (s): " + ", ".join(f"{k} {v:.0f}" for k, v in stages["slowest_species_s"].items()),
              flush=True)
    serial, _, _, stages = _timed_build(list(SUBSET), 1)
    parallel, _, _, _ = _timed_build(list(SUBSET), jobs)
    out["subset_profile"] = stages
    out["subset"] = {"species": list(SUBSET), "serial_s": serial, "parallel_s": parallel, "jobs": jobs,
                     "speedup": serial / parallel}
    print(f"   {len(SUBSET)} species cold: serial {serial:.1f} s, {jobs} workers {parallel:.1f} s: "
          f"{serial / parallel:.2f}x", flush=True)
    b = out["basins"] = bench_basins()
    print(f"   slider basins, {b['species']}, {b['frames']} frames: batched {b['batched_s']:.2f} s vs per pitch "
          f"{b['loop_s']:.2f} s: {b['ratio']:.1f}x, identical outcomes: {b['identical']}", flush=True)
    return out
