"""Benchmark 8: cost per co-simulation step (h = 0.01 s) of the native FMU, against the Python FMU and
glidecore.simulate, in fmpy and in a C master.

One 10 s glide of the flying snake at pitch 5 deg (physical units), measured back to back in one run:

* ``simulate``: :func:`glidecore.simulate` with output every 0.01 s, per output step;
* ``python_fmi2`` / ``native_fmi2`` / ``native_fmi3``: the FMUs in fmpy's low-level API, one set of the
  pitch, ``doStep`` and a get of the four states per step (:func:`benchmarks.fmu_bench._loop`);
* ``c_host``: the native FMI 2 binary driven by a C program (dlopen, the same calls per step, timed with
  ``clock_gettime``): the FMU's own work without any Python.

Accuracy: the largest relative deviation of each run's final state from ``simulate``.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from .fmu_bench import H, PITCH, T_END, V0, _loop

C_TIMER = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{ (void)e; (void)n; (void)s; (void)c; fprintf(stderr, "%s\n", m); }
int main(int argc, char **argv)
{
    void *h = dlopen(argv[1], RTLD_NOW);
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
    fmi2ValueReference vr[4] = {12, 13, 14, 15}, vp[3] = {0, 8, 9};
    fmi2Real x[4], start[3] = {PITCH, VX0, VZ0}, pitch = PITCH, best = 1e30;
    int rep, k;
    (void)argc;
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)dlsym(h, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)dlsym(h, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)dlsym(h, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = (fmi2ExitInitializationModeTYPE *)dlsym(h, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)dlsym(h, "fmi2DoStep");
    fmi2GetRealTYPE *get = (fmi2GetRealTYPE *)dlsym(h, "fmi2GetReal");
    fmi2SetRealTYPE *set = (fmi2SetRealTYPE *)dlsym(h, "fmi2SetReal");
    fmi2FreeInstanceTYPE *release = (fmi2FreeInstanceTYPE *)dlsym(h, "fmi2FreeInstance");
    for (rep = 0; rep < REPEATS; rep++) {
        struct timespec a, b;
        double t = 0.0, el;
        fmi2Component c = inst("bench", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
        if (!c) return 3;
        set(c, vp, 3, start);
        if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || enter(c) || leave(c)) return 4;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < NSTEPS; k++) {
            set(c, vp, 1, &pitch);
            if (step(c, k * H, H, fmi2True) != fmi2OK) return 5;
            get(c, vr, 4, x);
            t += H;
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        el = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
        if (el < best) best = el;
        release(c);
    }
    printf("%.9g %.17g %.17g %.17g %.17g\n", best / NSTEPS, x[0], x[1], x[2], x[3]);
    return 0;
}
"""


def _c_host(fmu: Path, tmp: Path, repeats: int) -> tuple[float, list]:
    import re

    from glidecore.fmu.native import fmi_headers

    with zipfile.ZipFile(fmu) as z:
        lib = next(n for n in z.namelist() if n.startswith("binaries/linux64/"))
        z.extract(lib, tmp)
        guid = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    (tmp / "timer.c").write_text(C_TIMER)
    include, _ = fmi_headers(2)
    exe = tmp / "timer"
    cc = shutil.which("cc") or shutil.which("gcc")
    defs = [f"-DPITCH={PITCH!r}", f"-DVX0={V0[0]!r}", f"-DVZ0={V0[1]!r}", f"-DH={H!r}",
            f"-DNSTEPS={int(round(T_END / H))}", f"-DREPEATS={repeats}"]
    subprocess.run([cc, "-std=c99", "-O2", "-D_POSIX_C_SOURCE=200809L", *defs, f"-I{include}", str(tmp / "timer.c"),
                    "-o", str(exe), "-ldl"], check=True)
    out = subprocess.run([str(exe), str(tmp / lib), guid], capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), [float(v) for v in out[1:]]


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
        per, final = _c_host(native[2], tmp, repeats=max(20, 4 * repeats))
        best["c_host"] = per
        finals["c_host"] = final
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
