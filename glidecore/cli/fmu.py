"""``glide fmu``: build the glide model as FMUs (FMI 2.0 co-simulation; FMI 3.0 co-simulation + model exchange)."""

from __future__ import annotations

from .common import data_argument, dump


def cmd_fmu_build(args) -> int:
    from ..errors import ParameterError
    from ..fmu import build_all, build_fmu

    versions = (2, 3) if args.fmi is None else (args.fmi,)
    if args.all:
        if args.species:
            raise ParameterError("give SPECIES or --all, not both")
        paths = build_all(versions, args.out, args.data, progress=not args.json)
    else:
        if not args.species:
            raise ParameterError("give a SPECIES (an id or a species file) or --all")
        paths = [build_fmu(s, v, args.out, args.data) for s in args.species for v in versions]
    if args.json:
        print(dump([str(p) for p in paths]))
    else:
        for p in paths:
            print(p)
    return 0


def add_parsers(sub) -> None:
    """Register ``glide fmu`` and its subcommands."""
    f = sub.add_parser("fmu", help="build the glide model as FMUs",
                       description="The glide model as Python-based FMUs with pitch as input (README: Using the "
                                   "FMU). Each FMU carries its species' coefficient tables and runs with numpy "
                                   "alone, in fmpy, libcosim or any FMI host that can run Python-based FMUs.")
    fsub = f.add_subparsers(dest="fmu_command", metavar="FMU_COMMAND", required=True)
    s = fsub.add_parser("build", help="write glide_<species>.fmu (FMI 2) and glide_<species>_fmi3.fmu (FMI 3)",
                        description="Build FMUs of SPECIES (ids or species files): glide_<species>.fmu, FMI 2.0 "
                                    "co-simulation (pythonfmu), and glide_<species>_fmi3.fmu, FMI 3.0 co-simulation "
                                    "and model exchange in one (pythonfmu3). Inputs: pitch (rad). Parameters: "
                                    "mass, area, chord, rho, g, x0, z0, vx0, vz0 (SI), rescaled, strict. Outputs: "
                                    "x, z, vx, vz, v, gamma, alpha, ax, az, lift, drag, cl, cd, landing_time, "
                                    "in_range, landed.\n\nJSON: the list of written paths.")
    s.add_argument("species", nargs="*", metavar="SPECIES")
    data_argument(s)
    s.add_argument("--fmi", type=int, choices=(2, 3), default=None, help="only this FMI version (default both)")
    s.add_argument("--all", action="store_true", help="every built-in species")
    s.add_argument("--out", default=".", metavar="DIR", help="output folder (default: the current folder)")
    s.add_argument("--json", action="store_true", help="print the written paths as JSON")
    s.set_defaults(func=cmd_fmu_build)
