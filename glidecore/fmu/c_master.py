"""A master in C without Python for a native FMI 2 co-simulation FMU: the tests check with it that a native
FMU runs on its own, and the benchmarks time its steps with it.

The program (:data:`C_SOURCE`) loads the FMU's binary with ``dlopen``, instantiates it (with the GUID and the
resource location, a ``file:`` URI of the extracted ``resources/`` folder, from which the binary reads the
species' tables), sets pitch (rad) and
the launch velocity (vx0, vz0; the FMU's units), initialises, and makes ``nsteps`` steps of ``h`` seconds,
setting the pitch and reading x, z, vx, vz at every step as a co-simulation master does; it repeats the glide
``repeats`` times and prints the best time per step (s) and the final state. It needs a C compiler, libc and
libdl only.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import OutputError

C_SOURCE = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{ (void)e; (void)n; (void)s; (void)c; fprintf(stderr, "%s\n", m); }
int main(int argc, char **argv)
{
    /* argv: library, guid, resource location, pitch, vx0, vz0, h, nsteps, repeats */
    void *h;
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
    fmi2ValueReference vr[4] = {VR_X, VR_Z, VR_VX, VR_VZ}, vp[3] = {VR_PITCH, VR_VX0, VR_VZ0};
    fmi2Real x[4] = {0.0, 0.0, 0.0, 0.0}, start[3], pitch, dt, best = 1e30;
    long k, nsteps, rep, repeats;
    if (argc != 10) {
        fprintf(stderr, "usage: %s LIBRARY GUID RESOURCES PITCH VX0 VZ0 H NSTEPS REPEATS\n", argv[0]);
        return 1;
    }
    pitch = strtod(argv[4], NULL);
    start[0] = pitch; start[1] = strtod(argv[5], NULL); start[2] = strtod(argv[6], NULL);
    dt = strtod(argv[7], NULL); nsteps = strtol(argv[8], NULL, 10); repeats = strtol(argv[9], NULL, 10);
    h = dlopen(argv[1], RTLD_NOW);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)dlsym(h, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)dlsym(h, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)dlsym(h, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = (fmi2ExitInitializationModeTYPE *)dlsym(h, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)dlsym(h, "fmi2DoStep");
    fmi2GetRealTYPE *get = (fmi2GetRealTYPE *)dlsym(h, "fmi2GetReal");
    fmi2SetRealTYPE *set = (fmi2SetRealTYPE *)dlsym(h, "fmi2SetReal");
    fmi2FreeInstanceTYPE *release = (fmi2FreeInstanceTYPE *)dlsym(h, "fmi2FreeInstance");
    for (rep = 0; rep < repeats; rep++) {
        struct timespec a, b;
        double el;
        fmi2Component c = inst("c_master", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2False);
        if (!c) return 3;
        if (set(c, vp, 3, start) != fmi2OK) return 4;
        if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || enter(c) || leave(c)) return 4;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < nsteps; k++) {
            if (set(c, vp, 1, &pitch) != fmi2OK) return 5;
            if (step(c, k * dt, dt, fmi2True) != fmi2OK) return 5;
            if (get(c, vr, 4, x) != fmi2OK) return 5;
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        el = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
        if (el < best) best = el;
        release(c);
    }
    printf("%.9g %.17g %.17g %.17g %.17g\n", best / (double)nsteps, x[0], x[1], x[2], x[3]);
    return 0;
}
"""


@dataclass
class CMasterRun:
    """What the C master printed: the best wall time per step (s) and the final state (x, z, vx, vz)."""

    seconds_per_step: float
    state: list


def build_c_master(folder) -> Path:
    """Compile :data:`C_SOURCE` into ``folder/c_master`` (-std=c99 -O2 -Wall -Wextra -Werror) and return it.

    Raises
    ------
    OutputError
        No C compiler, or the compiler failed (its message included).
    """
    from .native import fmi_headers, value_references

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise OutputError("the C master needs a C compiler (cc or gcc) on PATH")
    (folder / "c_master.c").write_text(C_SOURCE, encoding="utf-8")
    include, _ = fmi_headers(2)
    exe = folder / "c_master"
    vrs = value_references(2)
    defs = [f"-DVR_{n.upper()}={vrs[n]}" for n in ("x", "z", "vx", "vz", "pitch", "vx0", "vz0")]
    r = subprocess.run([cc, "-std=c99", "-O2", "-D_POSIX_C_SOURCE=200809L", "-Wall", "-Wextra", "-Werror", *defs,
                        f"-I{include}", str(folder / "c_master.c"), "-o", str(exe), "-ldl"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise OutputError(f"the C master did not compile: {r.stderr.strip()[-2000:]}")
    return exe


def run_c_master(fmu, folder, pitch: float, v0, h: float, nsteps: int, repeats: int = 1,
                 env: dict | None = None) -> CMasterRun:
    """Run the native FMI 2 FMU ``fmu`` in the C master (built into ``folder``): ``nsteps`` steps of ``h`` s at
    ``pitch`` (rad) from launch velocity ``v0`` = (vx0, vz0), ``repeats`` times. ``env``: the program's
    environment (default: PATH only, no Python in sight)."""
    folder = Path(folder)
    exe = build_c_master(folder)
    with zipfile.ZipFile(fmu) as z:
        lib = next(n for n in z.namelist() if n.startswith("binaries/linux64/") and n.endswith(".so"))
        z.extract(lib, folder)
        for n in z.namelist():
            if n.startswith("resources/") and not n.endswith("/"):
                z.extract(n, folder)
        guid = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    resources = (folder / "resources").resolve().as_uri()
    args = [str(exe), str(folder / lib), guid, resources, repr(float(pitch)), repr(float(v0[0])), repr(float(v0[1])),
            repr(float(h)), str(int(nsteps)), str(int(repeats))]
    r = subprocess.run(args, capture_output=True, text=True, env=env or {"PATH": "/usr/bin:/bin"})
    if r.returncode != 0:
        raise OutputError(f"the C master failed (exit {r.returncode}): {r.stderr.strip()[-2000:]}")
    out = r.stdout.split()
    return CMasterRun(float(out[0]), [float(v) for v in out[1:]])
