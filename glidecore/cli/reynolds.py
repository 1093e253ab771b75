"""``glide`` with a Reynolds family (issue 33): ``equilibria``, ``bifurcation``, ``vpd`` of a family; ``sizes``.

A family (a folder of solver polars, a solver CSV with several Re, or a species ``.toml`` whose
``[data] polar`` names one without a ``reynolds``) goes where a species id goes; the animal's size is
``--mass KG --area M2 --chord M`` (``--rho``), or the TOML's ``[physical]`` table. The size fixes
Re* = rho c V* / mu (V* = sqrt(c g / epsilon), epsilon = rho c S / (2 m), eq 2.4), and the curves are taken
at Re = Re* v. This module adds the size options to the ``equilibria`` and ``bifurcation`` parsers that
:mod:`glidecore.cli.dynamics` defines and runs the family's analysis when SPECIES is a family; for one pair of
curves those commands run as before.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import ParameterError
from ..scaling import RHO_AIR
from .common import data_argument, dump, pitch_rad

SIZE_FLAGS = ("mass", "area", "chord")


def size_arguments(parser, several: bool = False) -> None:
    """--mass KG, --area M2, --chord M (one value each, or with ``several`` one or N values) and --rho."""
    nargs = "+" if several else None
    parser.add_argument("--mass", type=float, nargs=nargs, metavar="KG",
                        help="the animal's mass in kg (a Reynolds family only)")
    parser.add_argument("--area", type=float, nargs=nargs, metavar="M2",
                        help="its projected wing area in m^2 (a Reynolds family only)")
    parser.add_argument("--chord", type=float, nargs=nargs, metavar="M", help="its chord in m (a Reynolds family only)")
    parser.add_argument("--rho", type=float, default=None, metavar="KG_M3",
                        help=f"air density in kg/m^3 (default {RHO_AIR:g}, or the species file's [physical] rho)")


def _family_given(args):
    from ..species.files import family_file

    from ..species.registry import REGISTRY

    name = args.species
    if name in REGISTRY or not (os.sep in name or "/" in name or os.path.lexists(name)):
        return None  # a registered id (as get_species: the id first), or no file at all
    return family_file(name)


class Size:
    """One animal's size: its scales (eq 2.4-2.6) and Re* = rho c V* / mu."""

    def __init__(self, scales, rho: float, label: str):
        from ..analysis.reynolds import reynolds_scale

        self.scales, self.rho, self.label = scales, rho, label
        self.re_star = reynolds_scale(scales.chord, scales.velocity, rho)


def _positive(flag, x):
    if not (np.isfinite(x) and x > 0):
        raise ParameterError(f"{flag} {float(x)!r}: give a finite positive number")
    return float(x)


def sizes_of(args, fam: dict) -> list[Size]:
    """The sizes of the command line (all three of --mass, --area, --chord), else the file's [physical]."""
    from ..scaling import Scales

    given = [f for f in SIZE_FLAGS if getattr(args, f, None) is not None]
    rho = _positive("--rho", args.rho) if args.rho is not None else fam["rho"]
    if given:
        missing = [f"--{f}" for f in SIZE_FLAGS if f not in given]
        if missing:
            raise ParameterError(f"{args.species}: a Reynolds family's size needs --mass KG --area M2 --chord M; "
                                 f"{' and '.join(missing)} missing")
        vals = {f: np.atleast_1d(getattr(args, f)).astype(float) for f in SIZE_FLAGS}
        n = max(v.size for v in vals.values())
        for f, v in vals.items():
            if v.size not in (1, n):
                raise ParameterError(f"--{f}: give one value or {n} (as many as the longest of --mass, --area, "
                                     f"--chord), got {v.size}")
            for x in v:
                _positive(f"--{f}", x)
        out = []
        for i in range(n):
            m, s, c = (float(vals[f][i if vals[f].size > 1 else 0]) for f in SIZE_FLAGS)
            out.append(Size(Scales.from_mass_area(m, c, s, rho), rho, f"mass {m:g} kg, area {s:g} m^2, chord {c:g} m"))
        return out
    phys = fam["physical"]
    if phys is None:
        raise ParameterError(f"{args.species} is a Reynolds family (curves at several Re): give the animal's size "
                             "with --mass KG --area M2 --chord M, or use a species .toml with [physical] chord_cm, "
                             "mass_g and area_cm2")
    label = (f"mass {phys.mass:g} kg, area {phys.area:g} m^2, chord {phys.chord:g} m"
             if phys.mass is not None and phys.area is not None else f"epsilon {phys.epsilon:g}, chord {phys.chord:g} m")
    return [Size(phys.scales(), rho, label)]


def _load(args):
    from ..analysis.reynolds import family_of

    fam = _family_given(args)
    if fam is None:
        return None, None, None
    sizes = sizes_of(args, fam)
    return fam, family_of(fam["source"], name=fam["name"]), sizes


def _one(sizes, args):
    if len(sizes) != 1:
        raise ParameterError(f"--mass, --area and --chord take one value each here; `glide sizes {args.species} "
                             "--mass M1 M2 ...` compares several sizes")
    return sizes[0]


def _refuse_size_flags(args) -> None:
    given = [f"--{f}" for f in SIZE_FLAGS if getattr(args, f, None) is not None]
    if given or getattr(args, "rho", None) is not None:
        raise ParameterError(f"{args.species} is one pair of curves, not a Reynolds family: "
                             f"{', '.join(given) or '--rho'}: only a family takes a size here (its size sets the Reynolds "
                             "number); for one curve give the size in the species file's [physical] table")


def equilibria_payload(family, size, pitch: float, physical: bool) -> list[dict]:
    """The JSON items of ``glide equilibria FAMILY``: each equilibrium's dict, with vx, vz, and with
    ``physical`` v_m_s, vx_m_s, vz_m_s and eigenvalues_per_s."""
    from ..analysis.reynolds import reynolds_equilibria

    out = []
    for e in reynolds_equilibria(family, pitch, size.re_star):
        d = e.as_dict()
        g = np.deg2rad(e.gamma_deg)
        d["vx"], d["vz"] = float(e.v * np.cos(g)), float(-e.v * np.sin(g))
        d["re_star"] = size.re_star
        if physical:
            sc = size.scales
            for k in ("v", "vx", "vz"):
                d[k + "_m_s"] = float(d[k] * sc.velocity)
            d["eigenvalues_per_s"] = [[re / sc.time, im / sc.time] for re, im in d["eigenvalues"]]
        out.append(d)
    return out


def _eigen_text(ev) -> str:
    return ", ".join(f"{re:.4g}" if im == 0 else f"{re:.4g}{'+' if im > 0 else '-'}{abs(im):.4g}i" for re, im in ev)


def equilibria_of_family(args, original):
    fam, family, sizes = _load(args)
    if fam is None:
        _refuse_size_flags(args)
        return original(args)
    size = _one(sizes, args)
    eqs = equilibria_payload(family, size, pitch_rad(args.pitch), args.physical)
    if args.json:
        print(dump(eqs))
        return 0
    print(f"{family.name}: Reynolds family (Re {', '.join(f'{r:g}' for r in family.reynolds)}) at {size.label}: "
          f"Re* {size.re_star:.6g}; {len(eqs)} equilibria at pitch {args.pitch:g} deg")
    speed, unit = ("v_m_s", "m/s") if args.physical else ("v", "rescaled")
    ev, evu = ("eigenvalues_per_s", "1/s") if args.physical else ("eigenvalues", "1/rescaled time")
    print(f"{'gamma_deg':>10} {'alpha_deg':>10} {'v':>9} {'Re':>9}  {'type':<14} eigenvalues")
    for e in eqs:
        print(f"{e['gamma_deg']:10.4f} {e['alpha_deg']:10.4f} {e[speed]:9.5g} {e['reynolds']:9.4g}  {e['type']:<14} "
              f"{_eigen_text(e[ev])}")
    print(f"v in {unit}; eigenvalues in {evu} (of the Jacobian with the speed partials through Re: docs, "
          "Reynolds-number-dependent gliders). Curves taken at Re = Re* v.")
    return 0


def bifurcation_of_family(args, original):
    from ..analysis.reynolds_bifurcation import reynolds_bifurcation

    fam, family, sizes = _load(args)
    if fam is None:
        _refuse_size_flags(args)
        return original(args)
    size = _one(sizes, args)
    d = reynolds_bifurcation(family, size.re_star, n_grid=max(801, args.samples))
    out = dict(d.as_dict(), species=family.name, size=size.label, family_reynolds=family.reynolds.tolist())
    if args.json:
        print(dump(out))
        return 0
    print(f"{family.name}: pitch bifurcation diagram of the Reynolds family at {size.label} (Re* {size.re_star:.6g})")
    for line in diagram_lines(d):
        print(line)
    return 0


def diagram_lines(d) -> list[str]:
    """The text lines of one diagram: folds, Hopf points, splits of the branch."""
    from ..analysis.reynolds_hopf import type_text

    lines = []
    for f in d.folds:
        lines.append(f"  fold ({f.kind}): pitch {f.pitch_deg:.4f} deg, glide angle {f.gamma_deg:.4f} deg, alpha "
                     f"{f.alpha_deg:.4f} deg, Re {f.reynolds:.4g}")
    for h in d.hopf:
        lines.append(f"  Hopf: pitch {h.pitch_deg:.4f} deg, glide angle {h.gamma_deg:.4f} deg, alpha "
                     f"{h.alpha_deg:.4f} deg, Re {h.reynolds:.4g}, omega {h.omega:.4f}, " + type_text(h))
    if not d.folds and not d.hopf:
        lines.append("  no fold and no Hopf point on the branch")
    s = d.summary()
    lines.append(f"  branch: {s['segments']} segment(s) inside the family's Reynolds range; types along it: "
                 + "; ".join(" -> ".join(seg) for seg in s["types_by_segment"]))
    b = d.branch
    for k in range(s["segments"]):
        idx = [i for i, sg in enumerate(b["segment"]) if sg == k]
        a0, a1 = b["alpha_deg"][idx[0]], b["alpha_deg"][idx[-1]]
        r0, r1 = b["reynolds"][idx[0]], b["reynolds"][idx[-1]]
        lines.append(f"  segment {k}: alpha {a0:.4g}..{a1:.4g} deg, Re {r0:.4g}..{r1:.4g} (beyond it the glide's Re "
                     "leaves the family's range, or CL <= 0: no data, no claim)")
    if d.not_unique_deg:
        lines.append("  note: the equilibrium speed is not unique at alpha {:.4g}..{:.4g} deg; the branch is not "
                     "followed there".format(*d.not_unique_deg))
    return lines


def add_parsers(sub) -> None:
    """Size options on ``equilibria`` and ``bifurcation`` (a family goes where a species goes), and ``sizes``."""
    for name, wrap in (("equilibria", equilibria_of_family), ("bifurcation", bifurcation_of_family)):
        p = sub.choices[name]
        size_arguments(p)
        original = p.get_default("func")
        p.set_defaults(func=lambda args, _w=wrap, _o=original: _w(args, _o))
        p.description += ("\n\nA Reynolds family (a folder of polars, a solver CSV with several Re, or a species "
                          ".toml whose [data] polar names one without 'reynolds') goes where SPECIES goes, with "
                          "--mass KG --area M2 --chord M (or the file's [physical]); each result then has its "
                          "'reynolds' (= Re* v) and 're_star'.")
    p = sub.choices["report"]
    size_arguments(p)
    original = p.get_default("func")
    p.set_defaults(func=lambda args, _o=original: report_with_families(args, _o))
    p.description += ("\n\nA Reynolds family (a folder of polars, a solver CSV with several Re, or a species .toml "
                      "whose [data] polar names one without 'reynolds') goes where SPECIES goes, with --mass KG "
                      "--area M2 --chord M (or the file's [physical]; one size for every family given): its page "
                      "--out/NAME.html shows its curves at the Reynolds numbers of its stable glides, its equilibria "
                      "with their Re and speed in m/s, and the bifurcation diagram of the Re-dependent model, and "
                      "names the sections not computed for a family (not cached; no index entry).")
    _add_sizes(sub)


def report_with_families(args, original):
    """``glide report``: the Reynolds families among SPECIES get a family page each (written first), the rest
    goes to the species report as before (with no rest and at least one family, no species report at all)."""
    from types import SimpleNamespace

    from ..errors import GlideError
    from ..report.family_report import family_page_id, write_family_report

    given = [*args.species, *(args.species_option or [])]
    families, rest = [], []
    for spec in given:
        one = SimpleNamespace(species=str(spec), mass=args.mass, area=args.area, chord=args.chord, rho=args.rho)
        fam = _family_given(one)
        if fam is None:
            rest.append(spec)
        else:
            families.append((fam, _one(sizes_of(one, fam), one)))
    if not families:
        flags = [f"--{f}" for f in (*SIZE_FLAGS, "rho") if getattr(args, f, None) is not None]
        if flags:
            raise ParameterError(f"{', '.join(flags)}: only a Reynolds family takes a size in `glide report` (a "
                                 "folder of polars, a solver CSV with several Re, or a species .toml naming one); "
                                 "none of the SPECIES given is one")
        return original(args)
    ids = [family_page_id(f) for f, _ in families]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise ParameterError(f"two families would write the same page {twice[0]}.html: give each its own folder "
                             "or file name, or write them with separate --out folders")
    taken = set(ids) & set(_species_ids(rest))
    if taken:
        raise ParameterError(f"a family and a species would both write {sorted(taken)[0]}.html: rename the family's "
                             "folder or file, or write them with separate --out folders")
    written, failed = [], []
    for (fam, size), pid in zip(families, ids):
        try:
            written.append(write_family_report(args.out, fam, size.scales, size.rho, size.label, pid))
        except GlideError as exc:
            failed.append(str(exc))  # glide's errors name the file
    for p in written:
        print(p)
    rc = 0
    if rest:
        args.species, args.species_option = rest, None
        rc = original(args)
    if failed:
        raise GlideError("family report failed: " + "; ".join(failed))
    return rc


def _species_ids(specs) -> list[str]:
    """The ids of the species among ``specs`` that load (one that does not is reported by the species report)."""
    from ..errors import GlideError
    from ..species import get_species

    out = []
    for spec in specs:
        try:
            out.append(get_species(spec).id)
        except GlideError:
            continue
    return out


def glider_size_of(args, fam: dict):
    """The :class:`~glidecore.analysis.reynolds_glide.GliderSize` of a family's FMU: --mass, --area, --chord
    (--rho, --mu), else the species file's [physical] mass, area and chord."""
    from ..analysis.reynolds import MU_AIR
    from ..analysis.reynolds_glide import GliderSize

    size = _one(sizes_of(args, fam), args)
    mu = _positive("--mu", args.mu) if args.mu is not None else MU_AIR
    if all(getattr(args, f, None) is not None for f in SIZE_FLAGS):
        return GliderSize(float(args.mass), float(args.area), float(args.chord), size.rho, mu, size.scales.g)
    phys = fam["physical"]
    if phys.mass is None or phys.area is None:
        raise ParameterError(f"{args.species}: a family's FMU needs the animal's mass, area and chord (its parameters): "
                             "give --mass KG --area M2 --chord M, or mass_g and area_cm2 in the file's [physical]")
    return GliderSize(phys.mass, phys.area, phys.chord, size.rho, mu, size.scales.g)


def fmu_build_of_family(args, original):
    """``glide fmu build FAMILY --mass .. --area .. --chord ..``: the family's FMI 2 co-simulation FMU."""
    from ..analysis.reynolds import family_of
    from ..fmu.family import build_family_fmu

    given = list(args.species or [])
    fams = []
    for name in given:
        args.species = name
        fams.append(_family_given(args))
    args.species = given
    if not any(f is not None for f in fams):
        if any(getattr(args, f, None) is not None for f in SIZE_FLAGS + ("rho", "mu")):
            raise ParameterError("--mass, --area, --chord, --rho and --mu are for the FMU of a Reynolds family (a "
                                 "folder of polars, a solver CSV with several Re, or a species .toml naming one); a "
                                 "species' FMU takes its size as parameters")
        return original(args)
    if len(given) != 1 or args.all or args.native or args.fmi == 3:
        raise ParameterError(f"{given[fams.index(next(f for f in fams if f is not None))]} is a Reynolds family: "
                             "build its FMU alone (one SPECIES), as FMI 2 co-simulation in Python (no --all, "
                             "--native or --fmi 3 for a family yet)")
    args.species = given[0]
    size = glider_size_of(args, fams[0])
    family = family_of(fams[0]["source"], name=fams[0]["name"])
    args.species = given
    path = build_family_fmu(family, size, args.out)
    if args.json:
        print(dump([str(path)]))
    else:
        print(path)
    return 0


def _family_route(p, handler, description: str) -> None:
    """``p`` (a subcommand's parser) takes a Reynolds family too: the size options and --mu, ``handler(args,
    original)`` in front of its function, and ``description`` appended to its --help."""
    size_arguments(p)
    p.add_argument("--mu", type=float, default=None, metavar="PA_S",
                   help="the air's dynamic viscosity in Pa s (a Reynolds family only; default 1.81e-5)")
    original = p.get_default("func")
    p.set_defaults(func=lambda args, _o=original: handler(args, _o))
    p.description += "\n\n" + description


def add_fmu_parsers(sub) -> None:
    """Size options on ``glide fmu build`` (a family's FMU); called after :mod:`glidecore.cli.fmu` made it."""
    fsub = next(a for a in sub.choices["fmu"]._actions if a.dest == "fmu_command")
    _family_route(fsub.choices["build"], fmu_build_of_family,
                  ("A Reynolds family (a folder of polars, a solver CSV with several Re, or a species .toml "
                      "whose [data] polar names one) with --mass KG --area M2 --chord M (--rho, --mu; or the file's "
                      "[physical]): <name>_family_fmi2.fmu, FMI 2.0 co-simulation, carrying the family's tables in "
                      "(alpha, ln Re) and the size; CL and CD at Re = rho |v| c / mu; one more output, reynolds."))


def vpd_of_family(args, original):
    """``glide vpd FAMILY --pitch DEG --mass .. --area .. --chord ..``: the family's velocity polar diagram
    (:func:`glidecore.analysis.reynolds_vpd.family_vpd`); one pair of curves runs the species' command."""
    import math

    from ..analysis.reynolds_vpd import family_vpd
    from .common import whole
    from .figures import vpd_box

    fam = _family_given(args)
    if fam is None:
        if getattr(args, "mu", None) is not None:
            raise ParameterError(f"{args.species} is one pair of curves, not a Reynolds family: --mu sets a family's "
                                 "Reynolds number only")
        _refuse_size_flags(args)
        return original(args)
    if args.inset:
        raise ParameterError(f"{args.species} is a Reynolds family: --inset draws the 2nd/3rd-order approximations "
                             "of the unstable manifold (SI 6.4), which are not computed for a family; leave it out")
    whole(args.n_edge, "--n-edge")
    whole(args.grid, "--grid")
    box = vpd_box(args.box)
    size = glider_size_of(args, fam)
    from ..analysis.reynolds import family_of

    family = family_of(fam["source"], name=fam["name"])
    d = family_vpd(family, size, pitch_rad(args.pitch), box=box, n_edge=args.n_edge, grid=args.grid)
    written = None
    if args.out:
        from ..report.vpd_figure import save_figure, vpd_figure

        written = save_figure(vpd_figure(d, nullclines=tuple(args.nullclines), title=d.title()), args.out)
    if args.json:
        out = d.as_dict()
        out["figure"] = str(written) if written else None
        print(dump(out))
        return 0
    members = ", ".join(f"{r:g}" for r in family.reynolds)
    print(f"{family.name}: velocity polar diagram of the Reynolds family (Re {members})"
          f" at mass {size.mass:g} kg, area {size.area:g} m^2, chord {size.chord:g} m: Re* {d.re_star:.6g}, pitch "
          f"{args.pitch:g} deg; box vx in [{d.box[0]:g}, {d.box[1]:g}], vz in [{d.box[2]:g}, {d.box[3]:g}] (rescaled)")
    ends = {}
    for s in d.paths.status:
        ends[s] = ends.get(s, 0) + 1
    print(f"  {len(d.paths)} trajectories (DOP853, rtol {d.paths.rtol:g}, CL and CD at Re = Re* v): "
          + (", ".join(f"{n} {what}" for what, n in sorted(ends.items())) or "none"))
    for e in d.equilibria:
        print(f"  {e.type:<15} glide angle {math.degrees(e.gamma):8.3f} deg, vx {e.vx:.5f}, vz {e.vz:.5f}, "
              f"Re {e.reynolds:.4g}" + ("" if d.contains(e.vx, e.vz) else "  (outside the box)"))
    for sm in d.saddles:
        print(f"  saddle at {math.degrees(sm.saddle.gamma):.3f} deg: unstable branches "
              + "; ".join(b.end for b in sm.unstable) + "; stable branches " + "; ".join(b.end for b in sm.stable))
    print(f"  nullclines: {len(d.nullclines['vx'])} vx, {len(d.nullclines['vz'])} vz line(s); "
          f"{len(d.low_acceleration)} region(s) with |a| < {d.threshold:g} g")
    for n in d.notes:
        print(f"  note: {n}")
    if written:
        print(f"wrote {written}")
    return 0


def add_vpd_parsers(sub) -> None:
    """Size options on ``glide vpd`` (a family's diagram); called after :mod:`glidecore.cli.figures` made it."""
    _family_route(sub.choices["vpd"], vpd_of_family,
                  ("A Reynolds family (a folder of polars, a solver CSV with several Re, or a species .toml "
                      "whose [data] polar names one) goes where SPECIES goes, with --mass KG --area M2 --chord M "
                      "(--rho, --mu; or the file's [physical]): trajectories, equilibria (each with its 'reynolds'), "
                      "saddle manifolds and nullclines of the model with CL and CD at Re = Re* v; launches and "
                      "trajectories stop outside the family's Reynolds range. Not computed for a family (listed in "
                      "'notes'): the manifold's approximations (--inset), slow directions, periodic orbits, trial. "
                      "JSON adds re_star, size, family_reynolds_range, speed_range and notes."))


#: the most sizes one `glide sizes` compares
MAX_SIZES = 12


def cmd_sizes(args) -> int:
    from ..analysis.reynolds_bifurcation import qualitative_changes, reynolds_bifurcation, signature

    fam = _family_given(args)
    if fam is None:
        raise ParameterError(f"{args.species} is one pair of curves: its rescaled dynamics are the same at every size "
                             "(the paper's rescaling); `glide sizes` compares the sizes of a Reynolds family (a folder "
                             "of polars, a solver CSV with several Re, or a species .toml naming one)")
    sizes = sizes_of(args, fam)
    if len(sizes) > MAX_SIZES:
        raise ParameterError(f"{len(sizes)} sizes: give at most {MAX_SIZES}")
    from ..analysis.reynolds import family_of

    family = family_of(fam["source"], name=fam["name"])
    diagrams = [reynolds_bifurcation(family, s.re_star) for s in sizes]
    sigs = [signature(d) for d in diagrams]
    changes = qualitative_changes(sigs)
    out = {"species": family.name, "family_reynolds": family.reynolds.tolist(),
           "sizes": [dict(d.as_dict(samples=False), size=s.label, epsilon=s.scales.epsilon,
                          velocity_scale_m_s=s.scales.velocity, signature=g)
                     for s, d, g in zip(sizes, diagrams, sigs)],
           "changes": changes}
    if args.out:
        from ..report.reynolds_figure import sizes_figure
        from ..report.vpd_figure import save_figure

        out["figure"] = str(save_figure(sizes_figure(diagrams, [s.label for s in sizes],
                                                     f"{family.name}: the same shape at {len(sizes)} sizes"), args.out))
    if args.json:
        print(dump(out))
        return 0
    print(f"{family.name}: Reynolds family (Re {', '.join(f'{r:g}' for r in family.reynolds)}) at {len(sizes)} sizes")
    for i, (s, d, g) in enumerate(zip(sizes, diagrams, sigs)):
        print(f"[{i}] {s.label}: Re* {s.re_star:.6g}; {len(d.folds)} fold(s), {len(d.hopf)} Hopf point(s); at most "
              f"{g['most_equilibria']} equilibria at one pitch")
        for line in diagram_lines(d):
            print(line)
    if not changes:
        print("no qualitative change between these sizes (the same folds, Hopf points and stability types)")
    for c in changes:
        i, j = c["between"]
        print(f"qualitative change between [{i}] and [{j}]: " + "; ".join(c["changes"]))
    if args.out:
        print(f"figure: {out['figure']}")
    return 0


def _add_sizes(sub) -> None:
    s = sub.add_parser("sizes", help="one Reynolds family at several sizes: bifurcation diagrams side by side",
                       description="The pitch bifurcation diagrams (folds, Hopf points, stability along the branch) "
                                   "of the same shape at several sizes. SPECIES is a Reynolds family (a folder of "
                                   "polars, a solver CSV with several Re, or a species .toml whose [data] polar "
                                   "names one). Sizes: --mass KG... --area M2... --chord M..., each one value or "
                                   "as many as the longest (one value is used for every size), e.g. --mass 0.05 "
                                   "0.1 0.2 --area 0.015 --chord 0.06. The text names where the dynamics change "
                                   "qualitatively between consecutive sizes (folds, Hopf points, stability types "
                                   "along the branch, most equilibria at one pitch).\n\nJSON: {species, "
                                   "family_reynolds, sizes: [{size, re_star, epsilon, velocity_scale_m_s, folds, "
                                   "hopf, not_unique_alpha_deg, signature}], changes: [{between: [i, j], "
                                   "changes: [...]}], figure}.")
    s.add_argument("species", metavar="SPECIES")
    data_argument(s)  # accepted as everywhere (a family is a path: the data folder does not change it)
    size_arguments(s, several=True)
    s.add_argument("--out", metavar="FILE", help="draw the diagrams side by side: FILE.svg, .pdf or .png")
    s.add_argument("--json", action="store_true", help="machine-readable output (keys in the description)")
    s.set_defaults(func=cmd_sizes)
