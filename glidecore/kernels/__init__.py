"""Compiled kernels: glide's hottest loops in C, on the model the native FMUs carry, called through ctypes.

The equations have one C source, ``fmu_src/native/glide_core.h`` (tested equal to the Python model by the
native FMUs' tests); a kernel (``kernel.c``) is a loop of the library written in C around it, with the same
operations in the same order as its Python loop. A species' kernel library is compiled once with its exact
piecewise-polynomial tables (``glide_model.h`` from :func:`glidecore.kernels.header.table_lines`) by the system C
compiler, with the native FMUs' flags (no fused multiply-add), and kept in the cache (``$GLIDE_CACHE/kernels``,
sealed like every cached file: its SHA-256 and an HMAC
only this cache's key makes, see :mod:`glidecore.io.cache`), under a name made from the hash of everything it was built from.

Without a C compiler, or with ``GLIDE_KERNELS=0``, the Python loops run instead (one line is logged, once): the
same results, slower. Which of the two runs is decided in one place, :mod:`glidecore.integrate.backend`: only the
integration layer calls the kernels' integrators (this package imports nothing of it: it ranks below). Kernels,
and how their results compare with the Python loops (tested in ``tests/test_kernels.py``):

* :func:`drive_rk4`: the RK4 glide of the pitch-history fits (:mod:`glidecore.analysis.pitch_history`), whose
  Python loop took about 80 % of a fit; the same tables, bit for bit;
* :func:`orbit_rhs`: the orbit solver's variational system (:mod:`glidecore.integrate.variational`); the tables
  where Python evaluates the fitted spline: equal to rounding, the orbits to the shooting tolerance (1e-9);
* :func:`rk4_ensemble`: the basins' RK4 ensemble (:mod:`glidecore.integrate.rk4`); tables against the spline:
  states equal to 1e-13, the same outcomes;
* :func:`dop853_glides`: DOP853 on many glides (:func:`glidecore.integrate.dop853.solve_glides`: the paths of
  velocity polar diagrams, their manifold branches, the slider's frames), the numpy ``solve_many`` copy by copy;
  given numpy's own model (the tables) and C's order of the stage sums, bit for bit; against the numpy loop on
  the spline the same statuses, paths and ends to 1e-8 at rtol 1e-12 (step sequences differ by rounding); a
  VPD's paths 19-57x faster, a VPD 2.4-7.2x (85-372 ms -> 34-52 ms; benchmark 10);
* :func:`orbit_flow`: the orbit shooting's flow (the last state of
  :func:`glidecore.integrate.variational.solve_variational`, for Newton's residual) on the same C DOP853 (8
  components) with solve_ivp's step-size control and its stray event (a sign change at a step's end: diverged); not
  bit for bit (scipy sums the stages with BLAS, and at rtol 1e-11 its error estimate feels that rounding): final
  states to 1e-13, Phi to 1e-7, the orbits to the shooting tolerance (period 1.3e-9, multipliers 1e-8 near the
  kinematic squirrel's Hopf point, closer to the Python path than scipy's stepping on the compiled right-hand side
  was); the converged orbits' dense output stays scipy's, once per orbit, now most of the time left (benchmark 10).
"""

from __future__ import annotations

import ctypes
import logging
import os
import shutil
import subprocess
import tempfile
import weakref
from importlib import resources
from pathlib import Path

import numpy as np

from ..io.cache import content_hash, entry, make_folder, seal, verified
from ..io.output import write_atomic
from .header import C_FLAGS, dop853_header, table_lines

log = logging.getLogger(__name__)

#: the native FMUs' flags, less the unused-function warning: a kernel uses a part of glide_core.h
CFLAGS = (*C_FLAGS, "-Wno-unused-function")
#: what glide_core.h needs of glide_model.h besides the tables (the FMU's defaults, unused by the kernels)
_DEFAULTS = ["#define GLIDE_HAS_PHYSICAL 1",
             *(f"#define GLIDE_DEF_{n} 0.0" for n in ("MASS", "AREA", "CHORD", "RHO", "G", "X0", "Z0", "VX0", "VZ0")),
             "#define GLIDE_DEF_RESCALED 0", "#define GLIDE_DEF_STRICT 0"]

_loaded: dict = {}
#: the library of each tables object already asked for (no hashing on every call)
_of_tables = weakref.WeakKeyDictionary()
_said = set()


def _say_once(key: str, text: str) -> None:
    if key not in _said:
        _said.add(key)
        log.info(text)


def enabled() -> bool:
    """Whether kernels may be used: not switched off by ``GLIDE_KERNELS=0`` and a C compiler is on the PATH."""
    if os.environ.get("GLIDE_KERNELS", "1").strip().lower() in ("0", "no", "off", "false"):
        return False
    if not find_compiler():
        _say_once("cc", "no C compiler (set CC or install gcc): glide runs its loops in Python (the same results, "
                        "slower)")
        return False
    return True


_found: dict = {}


def find_compiler() -> str | None:
    """``$CC``, else cc or gcc on the PATH (looked up once per value of CC and PATH)."""
    key = (os.environ.get("CC"), os.environ.get("PATH"))
    if key not in _found:
        _found[key] = key[0] or shutil.which("cc") or shutil.which("gcc")
    return _found[key]


def _sources() -> tuple[str, str]:
    kernel = resources.files(__name__).joinpath("kernel.c").read_text()
    core = resources.files("glidecore.fmu_src").joinpath("native", "glide_core.h").read_text()
    return kernel, core


def model_header(tables) -> str:
    """``glide_model.h`` of a kernel library: the tables of ``tables`` (a CoefficientTables) exactly."""
    return "\n".join(["/* generated by glide for its compiled kernels */", "#ifndef GLIDE_MODEL_H",
                      "#define GLIDE_MODEL_H", "#include <math.h>", "", *table_lines(tables.as_dict()), *_DEFAULTS,
                      "", "#endif", ""])


def library(tables):
    """The kernel library of ``tables`` (a :class:`~glidecore.runtime.tables.CoefficientTables`), compiled or
    taken from the cache; None when kernels are off or the build fails (logged once)."""
    if not enabled():
        return None
    try:
        return _of_tables[tables]
    except (KeyError, TypeError):
        pass
    lib = _library(tables)
    try:
        _of_tables[tables] = lib
    except TypeError:  # not weakly referable: looked up by content each time
        pass
    return lib


def _library(tables):
    kernel, core = _sources()
    header = model_header(tables)
    tableau = dop853_header()
    cc = find_compiler()
    key = content_hash(kernel, core, header, tableau, " ".join(CFLAGS), cc, digits=16)
    if key in _loaded:
        return _loaded[key]
    lib = None
    try:
        path = entry("kernels", f"glide_kernel_{key}.so")  # no link, no foreign folder on the way (else private)
        if verified(path):
            lib = ctypes.CDLL(str(path))
        else:
            lib = _build(kernel, core, header, tableau, cc, path)
        _declare(lib)
    except (OSError, subprocess.SubprocessError, RuntimeError, AttributeError) as exc:
        _say_once(f"build-{key}", f"the compiled kernels could not be built ({exc}): glide runs its loops in "
                                  "Python (the same results, slower)")
        lib = None
    _loaded[key] = lib
    return lib


def _build(kernel: str, core: str, header: str, tableau: str, cc: str, path: Path):
    """Compile the library, load it from its build folder (so that this process never depends on the cache
    entry, which another process building the same library may be replacing), then keep it in the cache (best
    effort: a cache that cannot be written only means building again next time)."""
    with tempfile.TemporaryDirectory(prefix="glide-kernel-") as tmp:
        t = Path(tmp)
        (t / "kernel.c").write_text(kernel)
        (t / "glide_core.h").write_text(core)
        (t / "glide_model.h").write_text(header)
        (t / "glide_dop853.h").write_text(tableau)
        out = t / "kernel.so"
        r = subprocess.run([cc, *CFLAGS, "-shared", f"-I{t}", str(t / "kernel.c"), "-o", str(out), "-lm"],
                           capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise RuntimeError(f"{cc} failed: {r.stderr.strip()[:500]}")
        lib = ctypes.CDLL(str(out))  # (the mapping outlives the file)
        try:
            make_folder(path.parent)
            write_atomic(path, out.read_bytes())
            seal(path)
        except OSError as exc:
            log.warning("the compiled kernels could not be kept in the cache (%s): they are built again next time",
                        exc)
    return lib


_D = ctypes.POINTER(ctypes.c_double)


def _declare(lib) -> None:
    lib.glide_drive_rk4.restype = None
    lib.glide_drive_rk4.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int, _D, _D, _D, _D,
                                    _D, _D, _D]
    lib.glide_orbit_rhs.restype = None
    lib.glide_orbit_rhs.argtypes = [ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p]
    p = ctypes.c_void_p
    lib.glide_rk4_ensemble.restype = None
    lib.glide_rk4_ensemble.argtypes = [ctypes.c_int, p, p, p, ctypes.c_int, ctypes.c_double, ctypes.c_int, p,
                                       ctypes.c_int, p, ctypes.c_double, p, p, ctypes.c_longlong, p, p, p]
    i, d = ctypes.c_int, ctypes.c_double
    lib.glide_dop853_glides.restype = ctypes.c_int
    lib.glide_dop853_glides.argtypes = [i, i, i, i, p, p, d, d, d, i, p, i, p, d, ctypes.c_longlong, p, p, p, p, p,
                                        p, p]
    ll = ctypes.c_longlong
    lib.glide_dop853_orbit.restype = ctypes.c_int
    lib.glide_dop853_orbit.argtypes = [d, p, d, d, d, d, d, d, ll, p, p]


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_D)


def drive_rk4(tables, rescaled: bool, k: float, g: float, h, th1, th2, th3, y0):
    """The RK4 glide of :class:`glidecore.integrate.rk4_sensitivity.SensitivityDrive` in C: K = len(h) steps of
    eq 2.3-2.4 (k = rho S / (2 m) in 1/m, g in m/s^2; eq 2.5-2.6 when ``rescaled``) with CL and CD of ``tables`` held
    past the data range, stage pitches ``th1`` (first), ``th2`` (both middle), ``th3`` (last stage) in rad,
    from ``y0`` = (x, z, vx, vz). Returns (Y (K + 1, 4), V (4, 2, K): the stage velocities), or None when
    kernels are not available (then run the Python loop)."""
    lib = library(tables)
    if lib is None:
        return None
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (h, th1, th2, th3, y0)]
    K = arrays[0].size
    if any(a.size != K for a in arrays[1:4]) or arrays[4].size != 4:
        raise ValueError("drive_rk4: h, th1, th2, th3 need one value per step and y0 four")
    Y = np.empty((K + 1, 4))
    V = np.empty((4, 2, K))
    lib.glide_drive_rk4(int(bool(rescaled)), float(k), float(g), K, *(_ptr(a) for a in arrays), _ptr(Y), _ptr(V))
    return Y, V


def orbit_rhs(model, pitch: float):
    """The right-hand side (t, y) -> dy/dt of the orbit solver's variational system (state, monodromy and pitch
    sensitivity: 8 components; :mod:`glidecore.integrate.variational`) in C, on the exact tables of ``model``
    (continued past the data range); None when kernels are off or ``model`` has no tables (then use the Python
    right-hand side: the same equations on the model itself, equal to rounding)."""
    tables = tables_of(model)
    lib = None if tables is None else library(tables)
    if lib is None:
        return None
    fn = lib.glide_orbit_rhs
    th = ctypes.c_double(float(pitch))

    def rhs(t, y):
        y = np.ascontiguousarray(y, dtype=float)
        if y.shape != (8,):
            raise ValueError(f"the orbit system has 8 components, got shape {y.shape}")
        out = np.empty(8)
        fn(th, y.ctypes.data, out.ctypes.data)
        return out

    return rhs


def tables_of(model):
    """The exact piecewise-polynomial tables of ``model`` (itself when it is tables), or None when it has none;
    remembered per model object."""
    from ..runtime.tables import CoefficientTables

    if isinstance(model, CoefficientTables):
        return model
    hit = _tables.get(id(model))
    if hit is not None and hit[0]() is model:
        return hit[1]
    from ..aero.tabulate import tables_from_model
    from ..errors import ParameterError

    try:
        t = tables_from_model(model)
    except ParameterError:  # a model without a piecewise-polynomial form: the Python path
        t = None
    try:
        ref = weakref.ref(model, lambda _, key=id(model): _tables.pop(key, None))
    except TypeError:  # not weakly referable: not remembered
        return t
    _tables[id(model)] = (ref, t)
    return t


#: id(model) -> (weak reference to the model, its tables or None)
_tables: dict = {}


def rk4_ensemble(model, theta, vx, vz, steps: int, h: float, out_idx, tg, capture: float, X, Z):
    """:func:`glidecore.integrate.rk4.ensemble` in C on the exact tables of ``model`` (rescaled units; CL and CD
    continued past the data range): ``theta`` (m,) pitches in rad, ``vx``, ``vz`` (m,) launches (replaced by the
    last states), ``out_idx`` the output steps, ``tg`` (m, k, 2) targets, ``X``, ``Z`` views (n_out, m) of
    C-ordered arrays for the states at the output steps. Returns (status (m,) 0 running, 1 left the data range,
    2 captured; target (m,); stop (m,) times, inf when running) or None when kernels are not available."""
    tables = tables_of(model)
    lib = None if tables is None else library(tables)
    if lib is None:
        return None
    m = int(np.size(vx))
    if not 0 <= steps <= 2**31 - 1:  # (an int in C)
        return None
    for a in (vx, vz, X, Z):
        if a.dtype != np.float64 or a.strides[-1] != 8:
            raise ValueError("rk4_ensemble: vx, vz, X and Z must be float64 with unit stride along the glides")
    if np.size(vz) != m or X.shape != Z.shape or X.shape[1] != m or X.strides != Z.strides:
        raise ValueError("rk4_ensemble: vx and vz must have one value per glide, X and Z be alike with one column "
                         "per glide")
    th = np.ascontiguousarray(theta, dtype=float)
    out = np.ascontiguousarray(out_idx, dtype=np.int64)
    targets = np.ascontiguousarray(tg, dtype=float)
    if out.size > X.shape[0] or (out.size and not 0 <= out.min() <= out.max() <= steps):
        raise ValueError("rk4_ensemble: X and Z need a row for every output step, each step within 0..steps")
    if th.shape != (m,) or targets.ndim != 3 or targets.shape[0] != m or targets.shape[2] != 2:
        raise ValueError("rk4_ensemble: theta needs one pitch per glide and tg the shape (m, k, 2)")
    status = np.zeros(m, dtype=np.intc)
    target = np.full(m, -1, dtype=np.int64)
    stop = np.full(m, np.inf)
    ld = X.strides[0] // 8 if X.shape[0] > 1 else m
    lib.glide_rk4_ensemble(m, th.ctypes.data, vx.ctypes.data, vz.ctypes.data, int(steps), float(h), out.size,
                           out.ctypes.data, targets.shape[1], targets.ctypes.data, float(capture), X.ctypes.data,
                           Z.ctypes.data, ld, status.ctypes.data, target.ctypes.data, stop.ctypes.data)
    return status, target, stop


#: the largest step count the DOP853 kernel takes (a C int, with room for the launch and the located end);
#: beyond it the Python loop runs
DOP853_MAX_STEPS = 2**31 - 3
#: rows of the DOP853 kernel's output buffer besides one copy's worst case (max_steps + 2 rows): the accepted
#: steps one call stores before it returns to have them copied out (memory stays bounded by both)
DOP853_ROWS = 1 << 16


def _library_for(model, alpha_range):
    """The kernel library of ``model``'s tables, or None: kernels off, no tables, or a data range that is not
    the tables' (the kernel's range margin would not be the system's)."""
    tables = tables_of(model)
    lib = None if tables is None else library(tables)
    if lib is None or tuple(float(a) for a in tables.alpha_range) != tuple(float(a) for a in alpha_range):
        return None
    return lib


def dop853_glides(model, alpha_range, mode: int, y0, pitch, t_end: float, rtol: float, atol: float,
                  max_steps: int, box=None, targets=None, capture: float = 0.0):
    """:func:`glidecore.integrate.dop853.solve_many` on the glides of
    :func:`glidecore.integrate.dop853.solve_glides` in C, copy by copy, on the exact tables of ``model``
    (rescaled units, CL and CD continued past the data range).

    Parameters
    ----------
    model : CoefficientModel
    alpha_range : (float, float)
        The system's data range (rad); it must be the tables' (else None: the kernel's range margin would not
        be the system's).
    mode : int
        The state: 0 (vx, vz) at ``pitch``; 1 (vx, vz, pitch), the pitch riding along as y[2]; 2 (vx, vz,
        direction) at ``pitch``, y' = direction * f.
    y0 : array, shape (d, n)
        The launches (d = 2 in mode 0, else 3), rescaled velocities.
    pitch : array, shape (n,)
        Pitch of each copy (rad; in mode 1, y0[2]).
    t_end, rtol, atol, max_steps
        As :func:`~glidecore.integrate.dop853.solve_many`.
    box : 4 floats or None
        (vx_min, vx_max, vz_min, vz_max), rescaled.
    targets : array (n, k, 2) or None
        Each copy's targets (vx, vz), +inf pads; a forward copy stops within ``capture`` of one.

    Returns
    -------
    (t, y, f, code, t_end, steps) or None
        Per copy lists of its accepted times (k,), states (d, k) and derivatives (d, k); per copy arrays of
        its status (0 time limit, 1 margin, 2 step limit), end time and accepted steps. None when kernels are
        off, ``model`` has no tables, its range differs, or ``max_steps`` or the number of copies exceed a C int
        (then run the numpy loop).
    """
    lib = _library_for(model, alpha_range)
    if lib is None:
        return None
    if mode not in (0, 1, 2):
        raise ValueError(f"dop853_glides: mode must be 0, 1 or 2, got {mode!r}")
    y0 = np.asarray(y0)
    d = 2 if mode == 0 else 3
    if y0.dtype.kind not in "fiu" or y0.ndim != 2 or y0.shape[0] != d:
        raise ValueError(f"dop853_glides: y0 must be a real array of shape ({d}, n) in mode {mode}, got "
                         f"{y0.dtype} {y0.shape}")
    n = y0.shape[1]
    if not (isinstance(max_steps, (int, np.integer)) and max_steps >= 0):
        raise ValueError(f"dop853_glides: max_steps must be a whole number >= 0, got {max_steps!r}")
    if max_steps > DOP853_MAX_STEPS or n > 2**31 - 1:
        return None
    if np.shape(pitch) not in ((), (n,)):
        raise ValueError(f"dop853_glides: pitch must be one number or one per copy ({n}), got shape {np.shape(pitch)}")
    start = np.ascontiguousarray(y0.T, dtype=float)  # a row per copy
    th = np.ascontiguousarray(np.broadcast_to(np.asarray(pitch, dtype=float), (n,)))
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(th))):
        raise ValueError("dop853_glides: the launches and pitches must be finite")
    if mode == 1 and not np.array_equal(th, start[:, 2]):
        raise ValueError("dop853_glides: in mode 1 the pitches are the launches' third component")
    for name, v in (("t_end", t_end), ("rtol", rtol), ("atol", atol), ("capture", capture)):
        if not (isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v)):
            raise ValueError(f"dop853_glides: {name} must be a finite number, got {v!r}")
    if not (t_end > 0 and rtol > 0 and atol > 0):
        raise ValueError("dop853_glides: t_end, rtol and atol must be positive")
    b = None
    if box is not None:
        b = np.ascontiguousarray(box, dtype=float)
        if b.shape != (4,) or not np.all(np.isfinite(b)):
            raise ValueError(f"dop853_glides: box must be 4 finite numbers, got {box!r}")
    tg, k = None, 0
    if targets is not None:
        tg = np.ascontiguousarray(targets, dtype=float)
        if tg.ndim != 3 or tg.shape[0] != n or tg.shape[2] != 2 or np.any(np.isnan(tg)) or tg.shape[1] > 2**31 - 1:
            raise ValueError(f"dop853_glides: targets must have the shape ({n}, k, 2) without NaN, got {tg.shape}")
        k = tg.shape[1]
        if k == 0:
            tg = None
    rows = np.zeros(n, dtype=np.int64)
    code = np.zeros(n, dtype=np.intc)
    t_stop = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    cap = int(max_steps) + 2 + DOP853_ROWS
    T, Y, F = np.empty(cap), np.empty((cap, d)), np.empty((cap, d))
    ts, ys, fs = [], [], []
    first = 0
    while first < n:
        nxt = lib.glide_dop853_glides(n, first, mode, d, start.ctypes.data, th.ctypes.data, float(t_end),
                                      float(rtol), float(atol), int(max_steps),
                                      None if b is None else b.ctypes.data, k,
                                      None if tg is None else tg.ctypes.data, float(capture), cap, T.ctypes.data,
                                      Y.ctypes.data, F.ctypes.data, rows.ctypes.data, code.ctypes.data,
                                      t_stop.ctypes.data, steps.ctypes.data)
        if nxt <= first:  # (cannot happen: the buffer holds one copy's worst case)
            raise RuntimeError("dop853_glides: the kernel made no progress")
        a = 0
        for j in range(first, nxt):
            z = a + int(rows[j])
            ts.append(T[a:z].copy())
            ys.append(Y[a:z].T.copy())
            fs.append(F[a:z].T.copy())
            a = z
        first = nxt
    return ts, ys, fs, code, t_stop, steps


#: the orbit flow's guard on accepted steps (solve_ivp has none), after which it is reported diverged: a flow of
#: a converged orbit takes 30-150 steps a period; one started next to v = 0, where the equations are singular,
#: never ends (solve_ivp neither: it crawls on at ~50 us a step), and 10^6 steps take ~6 s in C
ORBIT_MAX_STEPS = 10**6


def orbit_flow(model, alpha_range, pitch: float, y0, T: float, rtol: float, atol: float, margin: float,
               v_min: float, v_max: float, max_steps: int = ORBIT_MAX_STEPS):
    """:func:`glidecore.integrate.variational.solve_variational` in C: ``solve_ivp(method="DOP853")`` of the orbit
    solver's variational system (:func:`orbit_rhs`'s 8 components) from ``y0`` over [0, ``T``] at ``pitch`` (rad),
    with solve_ivp's step-size control, on the exact tables of ``model`` (continued past the data range), stopping
    where the stray margin min(range margin + ``margin``, v - ``v_min``, ``v_max`` - v) changes sign at the end
    of a step (solve_ivp's terminal event, not located: only whether it fired).

    Returns (y (8,), reached, steps): the last state, whether the flow reached T (False: the flow diverged: the
    stray event fired, the step fell below solve_ivp's smallest, or ``max_steps`` steps did not reach T) and the
    accepted steps; or None when kernels are off, ``model`` has no tables, its range differs from
    ``alpha_range``, or T is not > 0 (then run solve_ivp).
    """
    lib = _library_for(model, alpha_range)
    if lib is None:
        return None
    y = np.asarray(y0)
    if y.dtype.kind not in "fiu" or y.shape != (8,):
        raise ValueError(f"orbit_flow: y0 must be 8 real numbers, got {y.dtype} {y.shape}")
    y = np.ascontiguousarray(y, dtype=float)
    values = {"pitch": pitch, "T": T, "rtol": rtol, "atol": atol, "margin": margin, "v_min": v_min, "v_max": v_max}
    for name, v in values.items():
        if not (isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v)):
            raise ValueError(f"orbit_flow: {name} must be a finite number, got {v!r}")
    if not np.all(np.isfinite(y)):
        raise ValueError("orbit_flow: y0 must be finite")
    if not (rtol > 0 and atol > 0):
        raise ValueError("orbit_flow: rtol and atol must be positive")
    if not (isinstance(max_steps, (int, np.integer)) and 0 < max_steps <= 2**62):
        raise ValueError(f"orbit_flow: max_steps must be a whole number > 0, got {max_steps!r}")
    if not T > 0:  # (solve_ivp's backward or empty spans: its own path)
        return None
    out = np.empty(8)
    steps = ctypes.c_longlong(0)
    code = lib.glide_dop853_orbit(float(pitch), y.ctypes.data, float(T), float(rtol), float(atol), float(margin),
                                  float(v_min), float(v_max), int(max_steps), out.ctypes.data,
                                  ctypes.addressof(steps))
    if code not in (0, 1, 2, 3):
        raise RuntimeError(f"orbit_flow: unexpected status {code} from the kernel")
    return out, code == 0, int(steps.value)
