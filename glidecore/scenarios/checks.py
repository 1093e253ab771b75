"""What each scenario expects, computed by glidecore's analysis, and what the FMU's run measured.

Every check returns an :class:`Outcome`: the expected values (from the
equilibrium branch, the eigenvalues of eq 2.10, the folds, the continued
periodic orbits, the saddle manifolds or ``glidecore.simulate``), the values
measured on the FMU's outputs, the tolerances and whether all hold. Angles in
the outcomes are in degrees, rates and frequencies in 1/(time unit of the
scenario: rescaled or s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..analysis.bifurcation import critical_points
from ..analysis.equilibria import equilibria, equilibrium_state
from ..species import coefficients_of

DEG = 180.0 / math.pi


@dataclass
class Outcome:
    """The result of one check: expected vs measured, with tolerances; ``runs`` are the FMU runs made."""

    passed: bool
    expected: dict
    measured: dict
    tolerance: dict
    note: str = ""
    runs: list = field(default_factory=list)


@dataclass(frozen=True)
class Units:
    """Conversions from the paper's rescaled units to the scenario's: velocity V, time T (1 when rescaled)."""

    V: float = 1.0
    T: float = 1.0

    @property
    def L(self) -> float:
        return self.V * self.T


@lru_cache(maxsize=64)
def spec_defaults(species: str) -> dict:
    from ..fmu.spec import model_spec

    return model_spec(species)["defaults"]


def units_of(scenario) -> Units:
    """The FMU's own scales for the scenario: eps = rho c S / (2 m) from its default and given parameters."""
    if scenario.units == "rescaled":
        return Units()
    p = dict(spec_defaults(scenario.species))
    p.update({k: v for k, v in scenario.parameters.items() if k != "strict"})
    eps = p["rho"] * p["chord"] * p["area"] / (2.0 * p["mass"])
    return Units(V=math.sqrt(p["chord"] * p["g"] / eps), T=math.sqrt(p["chord"] / (p["g"] * eps)))


def _stable(species, pitch):
    return [e for e in equilibria(coefficients_of(species), pitch) if e.type.startswith("stable")]


def _nearest(eqs, gamma):
    return min(eqs, key=lambda e: abs(e.gamma - gamma)) if eqs else None


def _final_state(run):
    return float(run["gamma"][-1]), float(run["v"][-1])


def _state_check(scenario, run, pitch, u: Units, tol: float, label: str = ""):
    """Final glide angle and speed against the nearest stable equilibrium at ``pitch``."""
    eqs = _stable(scenario.species, pitch)
    g, v = _final_state(run)
    e = _nearest(eqs, g)
    if e is None:
        return False, {f"{label}equilibrium": "none stable at this pitch"}, {}, {}
    exp = {f"{label}gamma_deg": e.gamma * DEG, f"{label}v": e.v * u.V, f"{label}type": e.type}
    mea = {f"{label}gamma_deg": g * DEG, f"{label}v": v}
    ok = abs(g - e.gamma) <= tol and abs(v - e.v * u.V) <= tol * e.v * u.V
    return ok, exp, mea, {f"{label}gamma_rad": tol, f"{label}v_rel": tol}


def eigen_decay(scenario, run, e, u: Units, lo=1e-7, hi=1e-3) -> tuple[float, float]:
    """Decay rate and (for a focus) angular frequency of the FMU's approach to the equilibrium ``e``.

    The deviation of the velocity from the equilibrium is expressed in the eigen-coordinates of the
    Cartesian Jacobian there (:func:`glidecore.runtime.system.cartesian_jacobian`): for a node, the slow
    eigen-component decays exactly as exp(lambda_slow t) in the linear regime; for a focus, in the real
    basis [Re v, Im v] the deviation is exp(sigma t) times a rotation by omega t. The rate is the slope of
    the log of that amplitude, the frequency the slope of the rotation angle, both fitted while the
    amplitude falls from ``hi`` to ``lo`` times v* (in the scenario's time unit).
    """
    from ..runtime.system import cartesian_jacobian

    J = cartesian_jacobian(e.vx, e.vz, e.pitch, coefficients_of(scenario.species))
    w, vecs = np.linalg.eig(J)
    dx = np.vstack([run["vx"] / u.V - e.vx, run["vz"] / u.V - e.vz])
    if np.iscomplexobj(w) and abs(w[0].imag) > 0:
        M = np.column_stack([vecs[:, 0].real, vecs[:, 0].imag])
        y = np.linalg.solve(M, dx)
        amp, angle = np.hypot(y[0], y[1]), np.unwrap(np.arctan2(y[1], y[0]))
    else:
        y = np.linalg.solve(vecs.real, dx)
        k = int(np.argmin(np.abs(w.real)))
        amp, angle = np.abs(y[k]) * np.linalg.norm(vecs[:, k].real), None
    sel = (amp <= hi * e.v) & (amp >= lo * e.v)
    sel[:int(np.argmax(amp <= hi * e.v))] = False
    t = run.t[sel]
    if t.size < 5:
        return float("nan"), float("nan")
    rate = float(np.polyfit(t, np.log(amp[sel]), 1)[0])
    freq = float(abs(np.polyfit(t, angle[sel], 1)[0])) if angle is not None else float("nan")
    return rate, freq


# --- the checks --------------------------------------------------------------------------------------------
def check_settle(scenario, run_launch) -> Outcome:
    """Final state on the stable equilibrium (eq 2.9); decay rate Re(lambda) and, for a focus, Im(lambda)."""
    u = units_of(scenario)
    run = run_launch(scenario.initial)
    ex = scenario.expect
    pitch = scenario.pitch.final_rad()
    ok, exp, mea, tol = _state_check(scenario, run, pitch, u, ex["tolerance"])
    e = _nearest(_stable(scenario.species, pitch), _final_state(run)[0])
    if e is not None:
        focus = e.type == "stable focus"
        lam = e.eigenvalues
        slow = lam[np.argmin(np.abs(lam.real))]
        rate, w = eigen_decay(scenario, run, e, u)
        exp["decay_rate"] = float(slow.real) / u.T
        mea["decay_rate"] = rate
        tol["decay_rate_rel"] = ex["rate_tolerance"]
        ok = ok and abs(rate - exp["decay_rate"]) <= ex["rate_tolerance"] * abs(exp["decay_rate"])
        if focus:
            exp["frequency"] = float(abs(slow.imag)) / u.T
            mea["frequency"] = w
            tol["frequency_rel"] = ex["rate_tolerance"]
            ok = ok and abs(w - exp["frequency"]) <= ex["rate_tolerance"] * exp["frequency"]
    return Outcome(bool(ok), exp, mea, tol, runs=[run])


def check_step(scenario, run_launch) -> Outcome:
    """On the stable equilibrium of the first pitch before the last step, and on the final pitch's after."""
    u = units_of(scenario)
    run = run_launch(scenario.initial)
    tol = scenario.expect["tolerance"]
    ok, exp, mea, tols = _state_check(scenario, run, scenario.pitch.final_rad(), u, tol, "final_")
    # just before the last change of the input: settled on the earlier pitch's equilibrium (to 1e-4)
    i = int(np.searchsorted(run.t, scenario.pitch.last_change(), side="left")) - 1
    before = type(run)(run.host, run.t[:i + 1], {k: v[:i + 1] for k, v in run.data.items()}, run.ended)
    ok0, exp0, mea0, tol0 = _state_check(scenario, before, math.radians(scenario.pitch.deg[-2]), u, 1e-4, "before_")
    exp.update(exp0)
    mea.update(mea0)
    tols.update(tol0)
    different = abs(exp["final_gamma_deg"] - exp0["before_gamma_deg"]) > 0.01
    return Outcome(bool(ok and ok0 and different), exp, mea, tols, runs=[run],
                   note="" if different else "the two pitches have the same equilibrium")


def _jump_pitch(run, t0, t1):
    """Pitch (deg) where |d gamma/dt| peaks in [t0, t1]."""
    sel = (run.t >= t0) & (run.t <= t1)
    dg = np.abs(np.gradient(run["gamma"], run.t))
    i = np.flatnonzero(sel)[np.argmax(dg[sel])]
    return float(run["pitch"][i] * DEG), float(run.t[i])


def check_hysteresis(scenario, run_launch) -> Outcome:
    """A slow ramp out and back across a fold: the jump comes after the fold by the saddle-node passage delay,
    which scales as (ramp rate)^(2/3) (checked against glidecore.simulate at a 4x slower ramp), and the way
    back follows the other stable branch."""
    from ..simulation import simulate

    p = scenario.pitch
    if p.interpolation != "linear" or len(p.times) != 3:
        raise ValueError("a hysteresis scenario needs a ramp out and back: times = [t0, t1, t2]")
    start, turn = math.radians(p.deg[0]), math.radians(p.deg[1])
    c = coefficients_of(scenario.species)
    folds = [f for f in critical_points(c).folds if min(start, turn) < f.pitch < max(start, turn)]
    run = run_launch(scenario.initial)
    u = units_of(scenario)
    jump, tj = _jump_pitch(run, p.times[0], p.times[1])
    fold = min(folds, key=lambda f: abs(f.pitch * DEG - jump)) if folds else None
    exp, mea, tol = {}, {"jump_pitch_deg": jump}, {}
    ok = fold is not None
    if fold is not None:
        sign = 1.0 if turn > start else -1.0
        lag = sign * (jump - fold.pitch * DEG)
        rate = abs(p.deg[1] - p.deg[0]) / ((p.times[1] - p.times[0]) / u.T)  # deg per rescaled time
        exp.update(fold_pitch_deg=fold.pitch * DEG, fold_gamma_deg=fold.gamma * DEG, fold_kind=fold.kind)
        mea["lag_deg"] = lag
        # the same ramp four times slower in the library: the lag shrinks by 4^(2/3)
        slow_T = 4.0 * (p.times[1] - p.times[0]) / u.T
        e0 = _nearest(_stable(scenario.species, start), float(run["gamma"][0]))
        lib = simulate(c, (e0.vx, e0.vz), lambda t: start + (turn - start) * min(t / slow_T, 1.0), t_max=slow_T,
                       dt=0.05)
        dg = np.abs(np.gradient(lib.gamma, lib.t))
        lib_lag = sign * (lib.pitch[np.argmax(dg)] - fold.pitch) * DEG
        k_fmu, k_lib = lag / rate ** (2 / 3), lib_lag / (rate / 4) ** (2 / 3)
        exp["lag_over_rate^(2/3)"] = k_lib
        mea["lag_over_rate^(2/3)"] = k_fmu
        tol["lag_law_rel"] = 0.1
        cap = scenario.expect.get("tolerance_deg")
        if cap:
            tol["lag_deg_max"] = cap
        ok = lag > 0 and abs(k_fmu / k_lib - 1) <= 0.1 and (cap is None or lag <= cap)
        # the way back: on another stable branch than at the start
        g_start, g_end = float(run["gamma"][0]), float(run["gamma"][-1])
        e_end = _nearest(_stable(scenario.species, math.radians(p.deg[-1])), g_end)
        exp["start_gamma_deg"], exp["end_gamma_deg"] = e0.gamma * DEG, e_end.gamma * DEG
        mea["start_gamma_deg"], mea["end_gamma_deg"] = g_start * DEG, g_end * DEG
        tol["branch_deg"] = 0.5
        ok = ok and abs(g_end - e_end.gamma) * DEG <= 0.5 and abs(e_end.gamma - e0.gamma) * DEG > 1.0
    return Outcome(bool(ok), exp, mea, tol, runs=[run],
                   note="" if fold else "no fold of the branch between the ramp's pitches")


def _fate(scenario, run, u: Units) -> str:
    """'left the data range', 'equilibrium at G deg' (within 1e-3 of a stable one) or 'undecided'."""
    if not np.all(run["in_range"]):
        return "left the data range"
    e = _nearest(_stable(scenario.species, scenario.pitch.final_rad()), float(run["gamma"][-1]))
    if e is not None and math.hypot(run["vx"][-1] - e.vx * u.V, run["vz"][-1] - e.vz * u.V) < 1e-3 * e.v * u.V:
        return f"equilibrium at {e.gamma * DEG:.3f} deg"
    return "undecided"


def separatrix_launches(scenario) -> tuple[dict, dict, dict]:
    """Two launches (rescaled) across the stable manifold of the first saddle at the pitch, ``offset`` apart.

    The point is on the integrated stable manifold (:func:`glidecore.analysis.manifolds.saddle_manifolds`)
    about 0.1 (rescaled speed) from the saddle, on the branch that rises towards low speeds (the separatrix
    of the paper's figure 5); the two launches lie either side of it along the normal.
    """
    from ..analysis.manifolds import saddle_manifolds

    pitch = scenario.pitch.rad_at(scenario.start_time)
    ms = saddle_manifolds(scenario.species, pitch)
    if not ms:
        raise ValueError(f"no saddle at pitch {pitch * DEG:g} deg")
    m = ms[0]
    br = max(m.stable, key=lambda b: b.vz[-1] - b.vz[0])  # the branch going up (towards vz = 0)
    arc = br.arclength
    i = int(np.clip(np.searchsorted(arc, 0.1), 2, arc.size - 2))
    tx, tz = br.vx[i + 1] - br.vx[i - 1], br.vz[i + 1] - br.vz[i - 1]
    n = np.array([-tz, tx]) / math.hypot(tx, tz)
    half = scenario.initial["offset"] / 2
    p0 = np.array([br.vx[i], br.vz[i]])
    a, b = p0 + half * n, p0 - half * n
    info = {"saddle_gamma_deg": m.saddle.gamma * DEG, "point": p0.tolist(), "offset": scenario.initial["offset"]}
    return {"vx": float(a[0]), "vz": float(a[1])}, {"vx": float(b[0]), "vz": float(b[1])}, info


def check_separatrix(scenario, run_launch) -> Outcome:
    u = units_of(scenario)
    a, b, info = separatrix_launches(scenario)
    runs = [run_launch({"vx": x["vx"] * u.V, "vz": x["vz"] * u.V}) for x in (a, b)]
    runs[0].label, runs[1].label = "launch a (one side)", "launch b (other side)"
    fates = [_fate(scenario, r, u) for r in runs]
    ok = fates[0] != fates[1] and "undecided" not in fates
    return Outcome(bool(ok), {"fates": "different", "saddle_gamma_deg": info["saddle_gamma_deg"]},
                   {"fate_a": fates[0], "fate_b": fates[1]}, {"offset": info["offset"]}, runs=runs)


@lru_cache(maxsize=16)
def orbit_at(species: str, pitch_deg: float):
    """The periodic orbit at ``pitch_deg`` from the Hopf point whose branch covers it (continued, then shot)."""
    from ..analysis.orbits import orbits_at

    found = orbits_at(species, math.radians(pitch_deg))
    if not found:
        raise ValueError(f"no periodic orbit of {species} at pitch {pitch_deg:g} deg")
    return found[0]


def _cycle_measure(run, t_from):
    """Period (mean time between upward crossings of the mean glide angle) and glide-angle extremes."""
    sel = run.t >= t_from
    t, g = run.t[sel], run["gamma"][sel]
    y = g - 0.5 * (g.max() + g.min())
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    tc = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    period = float(np.mean(np.diff(tc))) if tc.size >= 3 else float("nan")
    return period, float(g.min()), float(g.max())


def check_limit_cycle(scenario, run_launch) -> Outcome:
    u = units_of(scenario)
    o = orbit_at(scenario.species, scenario.pitch.deg[-1])
    run = run_launch(scenario.initial)
    period, gmin, gmax = _cycle_measure(run, scenario.stop_time - 5 * o.period * u.T)
    tol = scenario.expect["tolerance"]
    exp = {"period": o.period * u.T, "gamma_min_deg": o.gamma_min * DEG, "gamma_max_deg": o.gamma_max * DEG,
           "stable": bool(o.stable)}
    mea = {"period": period, "gamma_min_deg": gmin * DEG, "gamma_max_deg": gmax * DEG}
    ok = (o.stable and abs(period - exp["period"]) <= tol * exp["period"]
          and abs(gmin - o.gamma_min) <= tol * o.gamma_min and abs(gmax - o.gamma_max) <= tol * o.gamma_max)
    return Outcome(bool(ok), exp, mea, {"relative": tol}, runs=[run])


def check_unstable_orbit(scenario, run_launch) -> Outcome:
    """Launches on the orbit's section just inside and just outside: inside converges to the focus."""
    u = units_of(scenario)
    pitch_deg = scenario.pitch.deg[-1]
    o = orbit_at(scenario.species, pitch_deg)
    c = coefficients_of(scenario.species)
    g, _, v, vx, vz = (float(x) for x in equilibrium_state(c, o.alpha_e))
    unit = np.array([math.cos(g), -math.sin(g)])
    k = scenario.initial["offset"]
    inside = (v + o.s * (1 - k)) * unit * u.V
    outside = (v + o.s * (1 + k)) * unit * u.V
    runs = [run_launch({"vx": float(p[0]), "vz": float(p[1])}) for p in (inside, outside)]
    runs[0].label, runs[1].label = f"{100 * k:g} % inside the orbit", f"{100 * k:g} % outside"
    fates = [_fate(scenario, r, u) for r in runs]
    focus = f"equilibrium at {g * DEG:.3f} deg"
    ok = (not o.stable) and fates[0] == focus and fates[1] != focus
    return Outcome(bool(ok), {"inside": focus, "outside": "not the focus", "orbit_period": o.period * u.T,
                              "orbit_stable": bool(o.stable)},
                   {"inside": fates[0], "outside": fates[1]}, {"offset_rel": k}, runs=runs)


def check_landing(scenario, run_launch) -> Outcome:
    """Touchdown time and distance against glidecore.simulate with the ground event, same sizes."""
    from ..scaling import Scales
    from ..simulation import simulate

    if len(scenario.pitch.times) != 1:
        raise ValueError("a landing scenario needs a constant pitch")
    if scenario.units != "physical" or scenario.initial.get("z", 0.0) <= 0:
        raise ValueError("a landing scenario needs units = 'physical' and a launch height z > 0")
    p = dict(spec_defaults(scenario.species))
    p.update({k: v for k, v in scenario.parameters.items() if k != "strict"})
    sc = Scales(p["rho"] * p["chord"] * p["area"] / (2 * p["mass"]), p["chord"], p["g"])
    init = scenario.initial
    run = run_launch(init)
    ref = simulate(scenario.species, (init["vx"], init["vz"]), scenario.pitch.final_rad(), physical=True,
                   scales=sc, height=init["z"], x0=init.get("x", 0.0), t_max=scenario.stop_time)
    tol = scenario.expect["tolerance"]
    exp = {"landing_time_s": float(ref.t[-1]), "landing_x_m": float(ref.x[-1]), "status": ref.status}
    if run["landed"][-1]:
        t_land, landed = float(run["landing_time"][-1]), True
    else:  # model exchange in fmpy: the run stops at the touchdown event, before the outputs after it are recorded
        landed = run.ended == "terminated" and abs(float(run["z"][-1])) < 1e-6
        t_land = float(run.t[-1]) if landed else float("nan")
    mea = {"landing_time_s": t_land, "landing_x_m": float(run["x"][-1]), "landed": landed}
    ok = (ref.status == "ground" and mea["landed"]
          and abs(mea["landing_time_s"] - exp["landing_time_s"]) <= tol * exp["landing_time_s"]
          and abs(mea["landing_x_m"] - exp["landing_x_m"]) <= tol * abs(exp["landing_x_m"]))
    return Outcome(bool(ok), exp, mea, {"relative": tol}, runs=[run])


def check_linearization(scenario, run_launch) -> Outcome:
    """The FMU linearised as a master would (FMI 3 model exchange: set the states, read the derivatives, central
    differences with one Richardson step), as a python-control StateSpace from pitch to glide angle: its poles
    against eq 2.10 and its static gain against the branch's pitch sensitivity d gamma*/d theta."""
    import control

    from ..analysis.linearize import pair_error
    from ..fmu.host import FmuInstance

    if scenario.fmu != "fmi3-me" or scenario.units != "rescaled":
        raise ValueError("a linearization scenario needs fmu = 'fmi3-me' and units = 'rescaled'")
    pitches = scenario.expect["pitches_deg"] or (scenario.pitch.deg[-1],)
    c = coefficients_of(scenario.species)
    rows, worst_pole, worst_gain = [], 0.0, 0.0
    h = 1e-5
    for pd in pitches:
        theta = math.radians(pd)
        lo, hi = c.alpha_range
        for e in equilibria(c, theta):
            if not (e.type.startswith("stable") or e.type == "saddle"):
                continue
            if min(e.alpha - lo, hi - e.alpha) < 1e-3:  # on the data edge: the FMU holds CL, CD past it
                continue
            with FmuInstance(run_launch.fmu, kind="me", start_values={"rescaled": True, "pitch": theta,
                                                                      "vx0": e.vx, "vz0": e.vz}) as f:
                x0 = [0.0, 0.0, e.vx, e.vz]

                def deriv(x, p=theta):
                    f.set("pitch", p)
                    f.set_states(x)
                    return np.array(f.derivatives()[2:])

                def central(k, s):
                    if k < 2:
                        xp, xm = list(x0), list(x0)
                        xp[2 + k] += s
                        xm[2 + k] -= s
                        return (deriv(xp) - deriv(xm)) / (2 * s)
                    return (deriv(x0, theta + s) - deriv(x0, theta - s)) / (2 * s)

                cols = [(4 * central(k, h / 2) - central(k, h)) / 3 for k in range(3)]
            A, B = np.column_stack(cols[:2]), cols[2].reshape(2, 1)
            v2 = e.vx * e.vx + e.vz * e.vz
            C = np.array([[e.vz / v2, -e.vx / v2]])  # d gamma / d(vx, vz), gamma = -atan2(vz, vx)
            ss = control.ss(A, B, C, [[0.0]])
            poles = np.asarray(control.poles(ss))
            gain = float(np.real(control.dcgain(ss)))
            pe = float(pair_error(poles, e.eigenvalues))
            ge = abs(gain - e.sensitivity) / max(abs(e.sensitivity), 1.0)
            worst_pole, worst_gain = max(worst_pole, pe), max(worst_gain, ge)
            rows.append({"pitch_deg": pd, "gamma_deg": e.gamma * DEG, "type": e.type, "pole_rel_error": pe,
                         "gain": gain, "sensitivity": float(e.sensitivity), "gain_error": ge})
    ex = scenario.expect
    types = {r["type"] for r in rows}
    ok = rows and worst_pole <= ex["pole_tolerance"] and worst_gain <= ex["gain_tolerance"]
    return Outcome(bool(ok), {"poles": "eq 2.10", "static_gain": "d gamma*/d theta", "equilibria": len(rows),
                              "types": sorted(types)},
                   {"max_pole_rel_error": worst_pole, "max_gain_error": worst_gain, "rows": rows},
                   {"pole_rel": ex["pole_tolerance"], "gain": ex["gain_tolerance"]})


def check_closed_loop(scenario, run_launch) -> Outcome:
    """A PI controller FMU holds the glide angle of an equilibrium that is unstable at fixed pitch (a saddle).

    The gains come from :func:`glidecore.fmu.controller.design_pi` (python-control, at the scenario's
    communication step); the pair runs in libcosim through an OSP system structure file, or in fmpy with a
    small master loop. Expected: the glide angle settles on the saddle's to ``tolerance`` (rad), while the
    same launch at the fixed trim pitch, open loop, leaves it.
    """
    from ..fmu.controller import build_controller, design_pi
    from .closed_loop import run_fmpy_pair, run_libcosim_pair, settling_time
    from .hosts import Run, start_values

    pitch = scenario.pitch.final_rad()
    design = design_pi(scenario.species, pitch, scenario.expect["equilibrium"], scenario.units, scenario.step)
    folder = Path(run_launch.fmu).parent / f"closed_loop_{run_launch.host}"
    ctl = build_controller(design, folder, stop_time=scenario.stop_time)
    gv = {k: v for k, v in start_values(scenario, scenario.initial).items() if k != "pitch"}
    cv = {"kp": design.kp, "ki": design.ki, "gamma_ref": design.gamma_ref, "pitch_trim": design.pitch_trim}
    if run_launch.host == "libcosim":
        data = run_libcosim_pair(folder / "system", run_launch.fmu, ctl, gv, cv, scenario.stop_time, scenario.step)
    else:
        data = run_fmpy_pair(run_launch.fmu, ctl, gv, cv, scenario.stop_time, scenario.step)
    t = data.pop("t")
    closed = Run(run_launch.host, t, data, "stop time", label="closed loop (PI controller FMU)")
    run_launch.runs.append(closed)
    open_loop = run_launch(scenario.initial)  # the same launch at the trim pitch, no controller
    open_loop.label = "open loop (pitch fixed at the trim)"
    tol = scenario.expect["tolerance"]
    err = closed["gamma"] - design.gamma_ref
    exp = {"gamma_deg": design.gamma_ref * DEG, "type": design.equilibrium_type, "kp": design.kp, "ki": design.ki,
           "closed_loop_poles": [[p.real, p.imag] for p in design.closed_loop_poles],
           "open_loop_poles": [[p.real, p.imag] for p in design.open_loop_poles]}
    open_err = float(np.max(np.abs(open_loop["gamma"] - design.gamma_ref)))
    mea = {"final_error_rad": float(abs(err[-1])), "settling_time": settling_time(t, err, tol),
           "open_loop_max_error_rad": open_err, "final_pitch_deg": float(closed["pitch"][-1] * DEG)}
    ok = abs(err[-1]) <= tol and math.isfinite(mea["settling_time"]) and open_err > 100 * tol
    return Outcome(bool(ok), exp, mea, {"gamma_rad": tol}, runs=[])


CHECKS = {"settle": check_settle, "step": check_step, "hysteresis": check_hysteresis,
          "separatrix": check_separatrix, "limit_cycle": check_limit_cycle, "unstable_orbit": check_unstable_orbit,
          "landing": check_landing, "linearization": check_linearization, "closed_loop": check_closed_loop}
