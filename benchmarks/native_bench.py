"""Benchmark 8: cost per co-simulation step (h = 0.01 s) of the native FMU, against the Python FMU and
glidecore.simulate, in fmpy and in a C master.

One 10 s glide of the flying snake at pitch 5 deg (physical units), measured back to back in one run:

* ``simulate``: :func:`glidecore.simulate` with output every 0.01 s, per output step;
* ``python_fmi2`` / ``native_fmi2`` / ``native_fmi3``: the FMUs in fmpy's low-level API, one set of the
  pitch, ``doStep`` and a get of the four states per step (:func:`benchmarks.fmu_bench._loop`);
* ``c_host``: the native FMI 2 binary driven by the C master of :mod:`glidecore.fmu.c_master` (dlopen, the
  same calls per step, timed with ``clock_gettime``; the tests run the same program): the FMU's own work
  without any Python.

Accuracy: the largest relative deviation of each run's final state from ``simulate``.

:func:`bench_native_build` times a species' native FMU build (issue 34), side by side in one run: today's
shared binary, cold (an empty cache: the binary compiled, Linux and, with mingw-w64, win64) and warm (the
binary cached: only the tables and the zip), against the per-species build of before
(:mod:`benchmarks.per_species_native`: the species' tables compiled in, every build compiling its binaries), with
the same platforms; the ratios per-species / cold and per-species / warm.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from .fmu_bench import H, PITCH, T_END, V0, _loop

def bench_native(repeats: int = 5) -> dict:
    import glidecore as g
    from glidecore.fmu import build_fmu
    from glidecore.fmu.native import build_native_fmu

    best: dict = {}
    finals: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        python2 = build_fmu("snake", 2, tmp)
        native = {v: build_native_fmu("snake", v, tmp / "native", windows=False) for v in (2, 3)}
        for _ in range(repeats):
            t0 = time.perf_counter()
            ref = g.simulate("snake", V0, PITCH, physical=True, t_max=T_END, dt=H)
            best["simulate"] = min(best.get("simulate", np.inf), (time.perf_counter() - t0) / (ref.t.size - 1))
            for key, path, v in (("python_fmi2", python2, 2), ("native_fmi2", native[2], 2),
                                 ("native_fmi3", native[3], 3)):
                per, rows = _loop(path, {"vx0": V0[0], "vz0": V0[1]}, v)
                best[key] = min(best.get(key, np.inf), per)
                finals[key] = [rows[-1][k] if isinstance(rows[-1], dict) else rows[-1][i]
                               for i, k in enumerate(("x", "z", "vx", "vz"))]
        from glidecore.fmu.c_master import run_c_master

        run = run_c_master(native[2], tmp / "c_master", PITCH, V0, H, int(round(T_END / H)),
                           repeats=max(20, 4 * repeats))
        best["c_host"] = run.seconds_per_step
        finals["c_host"] = run.state
    exact = np.array([ref.x[-1], ref.z[-1], ref.vx[-1], ref.vz[-1]])
    err = {k: float(np.max(np.abs(np.array(v) - exact) / np.maximum(np.abs(exact), 1.0))) for k, v in finals.items()}
    us = {k: v * 1e6 for k, v in best.items()}
    out = {"h_s": H, "t_end_s": T_END, "species": "snake", "pitch_deg": 5.0, "us_per_step": us,
           "rel_error_vs_simulate": err, "python_over_native_in_fmpy": best["python_fmi2"] / best["native_fmi2"],
           "simulate_over_c_host": best["simulate"] / best["c_host"]}
    print(f"   per step of h = {H} s over a {T_END} s glide (snake, pitch 5 deg):")
    print(f"     glidecore.simulate          {us['simulate']:8.2f} us")
    print(f"     Python FMU, FMI 2, fmpy     {us['python_fmi2']:8.2f} us")
    print(f"     native FMU, FMI 2, fmpy     {us['native_fmi2']:8.2f} us   ({out['python_over_native_in_fmpy']:.1f}x "
          "less than the Python FMU)")
    print(f"     native FMU, FMI 3, fmpy     {us['native_fmi3']:8.2f} us")
    print(f"     native FMU, FMI 2, C master {us['c_host']:8.2f} us   (aim < 2 us)")
    print("     largest relative deviation from simulate: " + ", ".join(f"{k} {v:.1e}" for k, v in err.items()))
    return out


def bench_native_build(species: str = "snake", repeats: int = 5) -> dict:
    """Seconds per native FMU build of ``species`` (FMI 2 and 3): per-species (before issue 34), shared binary cold
    (its own empty cache) and warm (best of ``repeats``); with the win64 binary when mingw-w64 is installed."""
    from glidecore.fmu import native as N

    from .per_species_native import build_per_species_fmu, old_sources

    windows = shutil.which(N.MINGW) is not None
    old_cache = os.environ.get("GLIDE_CACHE")
    rows = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            sources = old_sources(tmp / "old_sources")  # read from git once, outside the timings
            for v in (2, 3):
                os.environ["GLIDE_CACHE"] = str(tmp / f"cache{v}")  # empty: the first build compiles the binary
                t0 = time.perf_counter()
                N.build_native_fmu(species, v, tmp / "cold", windows=windows)
                cold = time.perf_counter() - t0
                warm = old = np.inf
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    N.build_native_fmu(species, v, tmp / "warm", windows=windows)
                    warm = min(warm, time.perf_counter() - t0)
                for _ in range(max(1, repeats // 2)):
                    t0 = time.perf_counter()
                    build_per_species_fmu(species, v, tmp / "old", windows=windows, sources=sources)
                    old = min(old, time.perf_counter() - t0)
                rows[f"fmi{v}"] = {"per_species_s": old, "shared_cold_s": cold, "shared_warm_s": warm,
                                   "per_species_over_cold": old / cold, "per_species_over_warm": old / warm}
    finally:
        if old_cache is None:
            os.environ.pop("GLIDE_CACHE", None)
        else:
            os.environ["GLIDE_CACHE"] = old_cache
    out = {"species": species, "win64": windows, "rows": rows}
    print(f"   a native FMU build of the {species} ({'Linux and win64' if windows else 'Linux'} binaries):")
    for k, r in rows.items():
        print(f"     {k}: per-species {r['per_species_s'] * 1e3:8.1f} ms, shared binary cold "
              f"{r['shared_cold_s'] * 1e3:8.1f} ms ({r['per_species_over_cold']:.2f}x), warm "
              f"{r['shared_warm_s'] * 1e3:8.1f} ms ({r['per_species_over_warm']:.0f}x less than per-species)")
    return out
