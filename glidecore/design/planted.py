"""Planted design problems: designs with a known solution, to measure the designer against.

Each problem takes a species, changes its curves by a known smooth correction (a B-spline of the design's own
basis, random and smoothed, seeded), and reads the targets off the *changed* species with glide's own
analysis (:mod:`glidecore.analysis.equilibria`, :func:`~glidecore.analysis.bifurcation.critical_points`,
:mod:`glidecore.design.verify`): a stable glide with its type and glide angle, a hysteresis window between
two folds, a window of pitches without saddles, a Hopf point with its criticality or none in a window, bounds
of d gamma*/d theta along a branch, a basin fraction. The limits are set so that the planted change uses a
stated fraction (50 to 95 %) of each: the largest |Delta CL| (or |Delta CL| / |CL| with its 10 % floor)
and the largest |Delta CD| / CD over the range. The design problem "reach these targets from the original
curves within these limits" then has a solution, the planted curves, which glide's analysis is checked to
verify (a problem whose planted curves miss a target is not made). A designer must find a verified design
for each and must never call one infeasible.

:func:`problems` makes them (``n`` problems over :data:`SPECIES`, every target kind), each a
:class:`Planted` with the design's TOML text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEG = 180.0 / math.pi
SPECIES = ("squirrel", "snake", "chukar", "sugar_glider", "flying_fish", "kinematic_squirrel")
KINDS = ("equilibrium", "bistable", "no_saddle", "hopf", "sensitivity", "basin")
#: stable glides added to an 'equilibrium' problem besides the first
EXTRA_GLIDES = 3
#: the fraction of each limit the planted change uses (uniform between these)
USAGE = (0.5, 0.95)


@dataclass
class Planted:
    """One planted problem: its name, species, target kinds, the fraction of each limit the planted change
    uses, and the design file's text."""

    name: str
    species: str
    kinds: tuple
    usage: dict
    text: str
    seed: int


def _correction(basis, base, rng, amp_l, amp_d):
    """Smooth random coefficients (c, d): max |Delta CL| = amp_l, max |Delta CD / CD| = amp_d on a fine grid."""
    n = basis.size
    fine = np.linspace(basis.lo, basis.hi, 2001)
    B = basis.matrix(fine)
    L0, D0 = base.clcd(fine)
    out = []
    for amp, rel in ((amp_l, False), (amp_d, True)):
        z = rng.standard_normal(n)
        for _ in range(2):
            z = np.convolve(np.r_[z[0], z, z[-1]], [0.25, 0.5, 0.25], mode="valid")
        if rel:  # relative to CD at each coefficient's support (its Greville point)
            k = basis.degree
            g = np.array([np.mean(basis.knots[j + 1:j + k + 1]) for j in range(n)])
            z = z * base.cd(g)
            ch = np.max(np.abs(B @ z) / D0)
        else:
            ch = np.max(np.abs(B @ z))
        out.append(z * amp / ch)
    return out


def _limits_text(base, model, basis, rng, relative_cl: bool):
    fine = np.linspace(basis.lo, basis.hi, 4001)
    L0, D0 = base.clcd(fine)
    L1, D1 = model.clcd(fine)
    ul, ud = rng.uniform(*USAGE, size=2)
    if relative_cl:
        used = float(np.max(np.abs(L1 - L0) / np.maximum(np.abs(L0), 0.1 * np.max(np.abs(L0)))))
        cl = f"cl_change_relative = {used / ul:.6f}"
    else:
        used = float(np.max(np.abs(L1 - L0)))
        cl = f"cl_change = {used / ul:.6f}"
    usedd = float(np.max(np.abs(D1 - D0) / D0))
    return f"[limits]\n{cl}\ncd_change_relative = {usedd / ud:.6f}\n", {"cl": float(ul), "cd": float(ud)}


def _eq_target(name, model, base, rng, used):
    from ..analysis.equilibria import equilibria, tau_delta

    for p in rng.permutation([-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]):
        eqs = [e for e in equilibria(model, math.radians(p)) if e.type in ("stable node", "stable focus")]
        rng.shuffle(eqs)
        for e in eqs:
            tau, delta = tau_delta(model, np.array([e.alpha]))
            disc = tau[0] ** 2 - 8 * delta[0]
            if tau[0] < 0.4 or delta[0] < 0.4 or abs(disc) < 1.5:
                continue  # too near a type boundary for the designer's margins
            if any(abs(e.alpha - a) < math.radians(4.0) for a in used):
                continue
            used.append(e.alpha)
            return (f'[[target]]\nname = "{name}"\nkind = "equilibrium"\npitch_deg = {p:g}\n'
                    f'gamma_deg = {e.gamma * DEG:.4f}\ntype = "{e.type}"\n'), e
    return None, None


def _bistable_target(name, model, diag):
    from .verify import fold_pairs

    pairs = fold_pairs(diag)
    for a, b in pairs:
        p2, p1 = a.pitch * DEG, b.pitch * DEG
        if p2 - p1 >= 0.5:
            return (f'[[target]]\nname = "{name}"\nkind = "bistable"\npitch_deg = [{p1:.4f}, {p2:.4f}]\n'
                    f'tolerance_deg = 0.1\n')
    return None


def _no_saddle_target(name, model, base, diag, rng):
    from .verify import saddle_pitches

    sp = saddle_pitches(model, diag)
    sb = saddle_pitches(base)
    # a window next to the changed species' saddles (where the base may have some), 1 deg wide
    cands = []
    for lo, hi in sp:
        cands += [(hi + 0.3, hi + 1.3), (lo - 1.3, lo - 0.3)]
    for lo, hi in sb:
        cands += [(lo, lo + 1.0), (hi - 1.0, hi)]
    cands += [(-1.0, 1.0)]
    rng.shuffle(cands)
    for a, b in cands:
        if -60 < a < b < 60 and not any(lo <= b + 0.3 and hi >= a - 0.3 for lo, hi in sp):
            return f'[[target]]\nname = "{name}"\nkind = "no_saddle"\npitch_deg = [{a:.3f}, {b:.3f}]\n'
    return None


def _hopf_target(name, diag, rng):
    hs = sorted(diag.hopf, key=lambda h: h.pitch)
    for h in rng.permutation(len(hs)) if hs else []:
        p = hs[h].pitch * DEG
        if all(abs(q.pitch * DEG - p) > 1.0 for q in hs if q is not hs[h]) and hs[h].criticality in (
                "subcritical", "supercritical"):
            return (f'[[target]]\nname = "{name}"\nkind = "hopf"\npitch_deg = [{p - 0.5:.4f}, {p + 0.5:.4f}]\n'
                    f'criticality = "{hs[h].criticality}"\n')
    # none in a window away from every Hopf point
    for c in (-2.0, 0.0, 2.0, 4.0):
        if all(abs(q.pitch * DEG - c) > 1.5 for q in hs):
            return f'[[target]]\nname = "{name}"\nkind = "hopf"\npitch_deg = [{c - 0.5:g}, {c + 0.5:g}]\ncount = 0\n'
    return None


def _sensitivity_target(name, model, rng):
    from ..analysis.equilibria import equilibria, tau_delta

    for p in rng.permutation([-2.0, 0.0, 2.0]):
        eqs = [e for e in equilibria(model, math.radians(p)) if e.type.startswith("stable")]
        for e in eqs:
            sens, prev, ok = [], e, True
            for q in np.linspace(p, p + 2.0, 41):
                cand = equilibria(model, math.radians(q))
                if not cand:
                    ok = False
                    break
                x = min(cand, key=lambda c: abs(c.gamma - prev.gamma))
                if abs(x.gamma - prev.gamma) * DEG > 2.0:
                    ok = False
                    break
                _, dl = tau_delta(model, np.array([x.alpha]))
                if dl[0] < 0.4:
                    ok = False
                    break
                sens.append(x.sensitivity)
                prev = x
            if not ok:
                continue
            lo, hi = float(np.min(sens)), float(np.max(sens))
            w = 0.1 + 0.2 * (hi - lo)
            return (f'[[target]]\nname = "{name}"\nkind = "sensitivity"\npitch_deg = [{p:g}, {p + 2.0:g}]\n'
                    f'gamma_deg = {e.gamma * DEG:.4f}\nmin = {lo - w:.4f}\nmax = {hi + w:.4f}\n')
    return None


def _basin_target(name, model, eq_text, e):
    from .spec import parse_design
    from .verify import basin_fraction

    p = float(eq_text.split("pitch_deg = ")[1].split("\n")[0])
    t = (f'[[target]]\nname = "{name}"\nkind = "basin"\npitch_deg = {p:g}\ngamma_deg = {e.gamma * DEG:.4f}\n'
         'fraction_min = FRACTION\nvx = [0.2, 3.0, 6]\nvz = [-2.0, 0.5, 4]\n')
    spec = parse_design(f'name = "b"\n[base]\nspecies = "squirrel"\n{t.replace("FRACTION", "0.5")}', "probe")
    frac, _ = basin_fraction(model, spec.targets[0])
    if frac < 0.2:
        return None
    return t.replace("FRACTION", f"{max(0.0, frac - 0.1):.3f}")


def make(species: str, kind: str, seed: int):
    """One planted problem on ``species`` with a target of ``kind`` (and an equilibrium beside the others),
    or None when this seed's changed species has no such feature that glide's analysis verifies."""
    from ..analysis.bifurcation import critical_points
    from .curves import CorrectionBasis, DesignedCoefficients
    from .spec import parse_design
    from .solve import base_model
    from .verify import all_met, verify

    rng = np.random.default_rng([seed, SPECIES.index(species) if species in SPECIES else 99, KINDS.index(kind)])
    head = f'name = "planted_{species}_{kind}_{seed}"\n[base]\nspecies = "{species}"\n'
    probe = parse_design(head + '[[target]]\nname = "x"\nkind = "no_saddle"\npitch_deg = [0, 1]\n', "probe")
    base, _ = base_model(probe)
    basis = CorrectionBasis(base.alpha_min, base.alpha_max, math.radians(5.0), 5)
    L0 = base.cl(np.linspace(base.alpha_min, base.alpha_max, 401))
    amp_l = float(rng.uniform(0.04, 0.12)) * float(np.sqrt(np.mean(L0 ** 2)))
    amp_d = float(rng.uniform(0.04, 0.12))
    c, d = _correction(basis, base, rng, amp_l, amp_d)
    model = DesignedCoefficients(base, basis, c, d, "planted")
    try:
        diag = critical_points(model)
    except Exception:  # noqa: BLE001  a changed species glide cannot analyse: not a problem to make
        return None
    used = []
    targets = []
    eq, e = _eq_target("glide", model, base, rng, used)
    if kind == "equilibrium":
        # up to four stable glides, 4 deg of angle of attack apart: they pin the curves at four angles, so the
        # design needs much of the planted change there
        if eq is None:
            return None
        targets.append(eq)
        for k in range(2, 2 + EXTRA_GLIDES):
            more, _ = _eq_target(f"glide{k}", model, base, rng, used)
            if more is not None:
                targets.append(more)
    else:
        fn = {"bistable": lambda: _bistable_target("window", model, diag),
              "no_saddle": lambda: _no_saddle_target("clear", model, base, diag, rng),
              "hopf": lambda: _hopf_target("hopf", diag, rng),
              "sensitivity": lambda: _sensitivity_target("sens", model, rng),
              "basin": lambda: None if eq is None else _basin_target("takeoff", model, eq, e)}[kind]
        try:
            t = fn()
        except Exception:  # noqa: BLE001
            t = None
        if t is None:
            return None
        targets.append(t)
        if eq is not None and kind != "hopf":
            targets.insert(0, eq)
            more, _ = _eq_target("glide2", model, base, rng, used)
            if more is not None:
                targets.insert(1, more)
    lim, usage = _limits_text(base, model, basis, rng, relative_cl=bool(seed % 2))
    text = head + lim + "".join(targets) + "[solve]\nstarts = 4\n[robustness]\nsamples = 0\n"
    spec = parse_design(text, f"planted {species} {kind} {seed}")
    if not all_met(verify(spec, model, base)):
        return None
    kinds = tuple(dict.fromkeys(t_.kind for t_ in spec.targets))
    return Planted(spec.name, species, kinds, usage, text, seed)


def problems(n: int = 42, seed: int = 0, kinds=KINDS, species=SPECIES) -> list[Planted]:
    """``n`` planted problems cycling over ``species`` and ``kinds`` (a species without the feature a kind
    needs is passed over for that kind), from ``seed``."""
    out = []
    k = 0
    tries = 0
    combos = [(s, kd) for kd in kinds for s in species]
    dead = set()
    while len(out) < n and tries < 40 * n:
        s, kd = combos[k % len(combos)]
        k += 1
        if (s, kd) in dead:
            continue
        got = None
        for j in range(4):
            tries += 1
            got = make(s, kd, seed + 1000 * j + k)
            if got is not None:
                break
        if got is None:
            dead.add((s, kd))
            if len(dead) == len(combos):
                break
            continue
        out.append(got)
    return out
