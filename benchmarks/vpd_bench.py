"""Benchmarks of issue 10: velocity polar diagrams, equilibria at many pitches, all the figures.

4. Trajectories of a velocity polar diagram: glidecore's vectorised DOP853
   (:func:`glidecore.trajectories.integrate_paths`) against a per-launch loop of
   ``solve_ivp`` (RK45, the paper's dopri5) with terminal events for the box and the data range, both at
   rtol 1e-12, atol 1e-14; accuracy: the largest end-state error of each against RK45 at rtol 1e-13 (on
   every 4th launch). Also the time of a whole diagram (trajectories, manifolds, nullclines, regions;
   no periodic orbits).
5. Equilibria at 4000 pitches: :func:`glidecore.analysis.equilibria.equilibria_at_pitches` against the
   paper's grid sweep (4000 pitches x 1000 glide angles, Newton from each sign change,
   :func:`benchmarks.baselines.grid_newton_branch`) and against calling :func:`equilibria` at each pitch;
   accuracy: the largest residual of eq 2.5-2.6 at the equilibria found.
6. All figures (:func:`glidecore.report.figure_set.write_figures`, SVG and PNG, two worker processes).
"""

from __future__ import annotations

import math
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from glidecore.analysis.equilibria import equilibria, equilibria_at_pitches
from glidecore.analysis.vpd import BOX, launch_velocities, velocity_polar_diagram
from glidecore.species import get_species
from glidecore.runtime.system import GlideSystem, cartesian_rhs
from glidecore.trajectories import integrate_paths

from .baselines import grid_newton_branch

RTOL, ATOL = 1e-12, 1e-14
CASES = (("snake", 5.0), ("squirrel", 0.0), ("sugar_glider", 10.0), ("chukar", 13.0))


def per_launch_loop(system, vx0, vz0, pitch, box=BOX, t_max=30.0, rtol=RTOL, atol=ATOL):
    """The plain way: one solve_ivp (RK45) per launch, stopped by events at the box and the data range."""
    def fun(t, y):
        return system.rhs(t, y, pitch, outside="extend")

    def data(t, y):
        return system.range_margin(y[0], y[1], pitch)

    # the box edges, offset 1e-13 outwards: launches on an edge start at 0, which solve_ivp would count as a
    # crossing at t = 0 and stop there (glide's margin stops only below 0)
    events = [data] + [(lambda t, y, k=k, s=s, b=b: s * (y[k] - b) + 1e-13) for k, s, b in
                       ((0, 1, box[0]), (0, -1, box[1]), (1, 1, box[2]), (1, -1, box[3]))]
    for e in events:
        e.terminal = True
    return [solve_ivp(fun, (0.0, t_max), [x, z], method="RK45", rtol=rtol, atol=atol, events=events)
            for x, z in zip(vx0, vz0)]


def bench_vpd(cases=CASES):
    rows = []
    for sid, deg in cases:
        c = get_species(sid).coefficients()
        pitch = math.radians(deg)
        system = GlideSystem(c)
        vx0, vz0 = launch_velocities(BOX)
        ok = system.range_margin(vx0, vz0, pitch) >= 0
        vx0, vz0 = vx0[ok], vz0[ok]
        t0 = time.perf_counter()
        P = integrate_paths(c, vx0, vz0, pitch, box=BOX, rtol=RTOL, atol=ATOL)
        t_glide = time.perf_counter() - t0
        t0 = time.perf_counter()
        base = per_launch_loop(system, vx0, vz0, pitch)
        t_base = time.perf_counter() - t0
        same_end = float(np.mean([abs(b.t[-1] - p[-1]) < 1e-6 for b, p in zip(base, P.t)]))
        err_g = err_b = 0.0
        for k in range(0, len(vx0), 4):
            for t_end, end, which in ((P.t[k][-1], (P.vx[k][-1], P.vz[k][-1]), "g"),
                                      (base[k].t[-1], base[k].y[:, -1], "b")):
                ref = solve_ivp(lambda t, y: system.rhs(t, y, pitch, outside="extend"), (0, t_end), [vx0[k], vz0[k]],
                                method="RK45", rtol=1e-13, atol=1e-15)
                e = float(np.max(np.abs(ref.y[:, -1] - np.asarray(end))))
                if which == "g":
                    err_g = max(err_g, e)
                else:
                    err_b = max(err_b, e)
        t0 = time.perf_counter()
        velocity_polar_diagram(c, pitch, orbits=False, trial=False)
        t_vpd = time.perf_counter() - t0
        rows.append({"species": sid, "pitch_deg": deg, "launches": int(len(vx0)), "glide_s": t_glide,
                     "loop_s": t_base, "ratio": t_base / t_glide, "glide_end_error": err_g, "loop_end_error": err_b,
                     "whole_diagram_s": t_vpd, "loop_over_whole_diagram": t_base / t_vpd,
                     "same_end_time_fraction": same_end})
        r = rows[-1]
        print(f"  {sid:<13} {deg:5.1f} deg  {r['launches']:3d} launches: glide {t_glide:6.3f} s, loop {t_base:6.2f} s"
              f" ({r['ratio']:.1f}x); end errors {err_g:.1e} vs {err_b:.1e} (same end time {same_end:.0%}); "
              f"whole diagram {t_vpd:.3f} s "
              f"({r['loop_over_whole_diagram']:.1f}x faster than the loop's trajectories alone)", flush=True)
    ratio = sum(r["loop_s"] for r in rows) / sum(r["glide_s"] for r in rows)
    print(f"   ratio loop/glide = {ratio:.1f}x  (aim >= 20x; whole diagram aim < 0.2 s)", flush=True)
    return {"ratio": ratio, "rows": rows}


def bench_equilibria(n_pitch=4000, n_gamma=1000, sids=("squirrel", "snake", "chukar", "sugar_glider",
                                                         "dragonfly", "flying_fish")):
    rows = []
    for sid in sids:
        c = get_species(sid).coefficients()
        pitches = np.radians(np.linspace(-45.0, 45.0, n_pitch))
        equilibria_at_pitches(c, pitches[:10])  # warm the model
        t0 = time.perf_counter()
        T = equilibria_at_pitches(c, pitches)
        t_vec = time.perf_counter() - t0
        ax, az = cartesian_rhs(T.vx, T.vz, T.pitch, c)
        res_vec = float(np.max(np.abs(np.concatenate([ax, az])))) if T.vx.size else 0.0
        t0 = time.perf_counter()
        base = grid_newton_branch(c, n_pitch, n_gamma)
        t_grid = time.perf_counter() - t0
        res_grid = 0.0
        for th, gs in zip(base["pitches"], base["equilibria"]):
            for gm in gs:
                L, D = c.clcd(gm + th)
                v = (L * L + D * D) ** -0.25
                a = cartesian_rhs(v * math.cos(gm), -v * math.sin(gm), th, c)
                res_grid = max(res_grid, float(np.max(np.abs(a))))
        t0 = time.perf_counter()
        step = 20
        for th in pitches[::step]:
            equilibria(c, th)
        t_each = (time.perf_counter() - t0) * step
        rows.append({"species": sid, "vectorised_s": t_vec, "grid_s": t_grid, "per_pitch_calls_s": t_each,
                     "ratio_grid": t_grid / t_vec, "ratio_per_pitch": t_each / t_vec,
                     "residual_vectorised": res_vec, "residual_grid": res_grid, "equilibria": int(T.alpha.size),
                     "grid_equilibria": int(sum(len(g) for g in base["equilibria"]))})
        r = rows[-1]
        print(f"  {sid:<13} {n_pitch} pitches: vectorised {t_vec * 1e3:6.1f} ms, grid sweep {t_grid:5.2f} s "
              f"({r['ratio_grid']:.0f}x), equilibria() per pitch {t_each:5.2f} s ({r['ratio_per_pitch']:.0f}x); "
              f"residuals {res_vec:.1e} vs {res_grid:.1e}; {r['equilibria']} vs {r['grid_equilibria']} equilibria",
              flush=True)
    ratio = sum(r["grid_s"] for r in rows) / sum(r["vectorised_s"] for r in rows)
    print(f"   ratio grid/vectorised = {ratio:.0f}x  (aim >= 50x, well under 50 ms per species)", flush=True)
    return {"ratio": ratio, "rows": rows, "grid": [n_pitch, n_gamma]}


def bench_figures():
    from glidecore.report.figure_set import write_figures

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        listing = write_figures(tmp, formats=("svg", "png"), progress=False)
        dt = time.perf_counter() - t0
    n = sum(len(f["panels"]) for f in listing["figures"])
    print(f"  all figures: {len(listing['figures'])} figures, {n} panels, SVG and PNG, in {dt:.1f} s "
          "(two worker processes; aim < 60 s)", flush=True)
    return {"seconds": dt, "figures": len(listing["figures"]), "panels": n}
