"""``glide ssp``: the glide FMU, alone or with the PI pitch controller, as an SSP 1.0 package (one file that
libcosim and other SSP tools run as a co-simulation system)."""

from __future__ import annotations

from .common import data_argument, dump


def _summary(info) -> list[str]:
    lines = [f"  SSP {info.version} system {info.name!r}: "
             + ", ".join(f"{c.name} ({c.source}, FMI {c.fmi_version} for {'/'.join(c.platforms)}, "
                         f"{len(c.parameters)} parameters"
                         + (f" in {c.parameter_set}" if c.parameter_set else "") + ")" for c in info.components)]
    for (a, b), (c, d) in info.connections:
        lines.append(f"  connection {a}.{b} -> {c}.{d}")
    step = f"step {info.step:g}" if info.step is not None else "no step (give from_ssp_file a step size)"
    stop = f", stop time {info.stop_time:g}" if info.stop_time is not None else ""
    lines.append(f"  default experiment: start {info.start_time:g}{stop}, {step}")
    return lines


def cmd_ssp_build(args) -> int:
    from ..ssp import build_ssp, read_ssp
    from .common import pitch_rad

    if args.out is not None:  # refused before the build: the package is read back by its name
        from ..errors import OutputError
        from ..io.paths import name_problem, shown_path

        why = name_problem(args.out)
        if why:
            raise OutputError(f"{shown_path(args.out)}: the SSP package to write: {why}; give another --out")
    path = build_ssp(args.species, args.out, controller=args.controller, native=args.native, fmi=args.fmi,
                     data_dir=getattr(args, "data", None), pitch=pitch_rad(args.pitch), launch=args.launch,
                     height=args.height, equilibrium=args.equilibrium, step=args.step)
    info = read_ssp(path)
    if args.json:
        print(dump(info.as_dict()))
        return 0
    print(path)
    for line in _summary(info):
        print(line)
    return 0


def cmd_ssp_check(args) -> int:
    from ..ssp import read_ssp

    info = read_ssp(args.file)
    if args.json:
        print(dump(info.as_dict()))
        return 0
    print(f"{args.file}: fine: every element libcosim reads checks out")
    for line in _summary(info):
        print(line)
    return 0


def add_parsers(sub) -> None:
    """Register ``glide ssp`` and its subcommands."""
    f = sub.add_parser("ssp", help="the glide FMU (and the PI controller) as an SSP 1.0 co-simulation package",
                       description="System Structure and Parameterization (SSP 1.0, the version libcosim reads): "
                                   "one .ssp file that holds the FMUs of a co-simulation system, how they are "
                                   "connected and their parameter values (docs: glide in Modelica, SSP and "
                                   "FMI tools).")
    fsub = f.add_subparsers(dest="ssp_command", metavar="SSP_COMMAND", required=True)
    s = fsub.add_parser("build", help="write <species>[_native][_closed_loop].ssp",
                        description="Write an SSP 1.0 package of SPECIES (an id or a species file), a zip "
                                    "holding: SystemStructure.ssd, the system: the component 'glider' (the "
                                    "species' FMI 2 co-simulation FMU, Python-based, or generated C with "
                                    "--native) and, with --controller, the component 'controller' (the PI pitch "
                                    "controller of `glide fmu build-controller`, designed with python-control "
                                    "to hold --equilibrium at --pitch), their inputs and outputs with units, the "
                                    "connections glider.gamma -> controller.gamma and controller.pitch -> "
                                    "glider.pitch, and the step (an OSP annotation, read by libcosim); "
                                    "resources/glider.ssv (and controller.ssv), the parameter sets: the "
                                    "species' sizes (mass, area, chord, rho, g), the launch (x0, z0, vx0, vz0), "
                                    "rescaled, strict, the pitch of a glider alone, and the gains (kp, ki, "
                                    "gamma_ref, pitch_trim, pitch_min, pitch_max), with units; and the FMUs "
                                    "under resources/. Run it with libcosim: "
                                    "CosimExecution.from_ssp_file(ssp_path='FILE.ssp'). The file is checked "
                                    "as `glide ssp check` does before it is written.\n\n"
                                    "--fmi 3 is refused: SSP 1.0 predates FMI 3 (SSP 2.0 added it) and "
                                    "libcosim runs FMI 2 co-simulation only.\n\n"
                                    "JSON: {path, name, ssp_version, components: [{name, source, fmi_version, "
                                    "model_identifier, platforms, parameter_set, connectors, parameters}], "
                                    "connections: [{from, to}], start_time, stop_time, step}.")
    s.add_argument("species", metavar="SPECIES")
    data_argument(s)
    s.add_argument("--controller", action="store_true",
                   help="add the PI pitch controller FMU in a loop with the glider (the closed-loop scenario)")
    s.add_argument("--native", action="store_true",
                   help="the glider as the native FMI 2 FMU (generated C; needs a C compiler) instead of the "
                        "Python-based one")
    s.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMUs: 2 (default; 3 is refused: SSP 1.0 and libcosim have no FMI 3)")
    s.add_argument("--pitch", type=float, default=0.0, metavar="DEG",
                   help="pitch in degrees: the glider's constant pitch, or the controller's trim (default 0)")
    s.add_argument("--equilibrium", choices=("saddle", "stable"), default="saddle",
                   help="what the controller holds (default: saddle)")
    s.add_argument("--launch", type=float, nargs=2, default=None, metavar=("VX", "VZ"),
                   help="launch velocity in the FMU's units (m/s; rescaled for species without sizes); default "
                        "the FMU's default launch, or the held equilibrium with --controller")
    s.add_argument("--height", type=float, default=None, metavar="Z",
                   help="launch height (z0 > 0 puts the ground at z = 0)")
    s.add_argument("--step", type=float, default=None, metavar="H",
                   help="communication step (default: the FMU's default experiment; 0.01 with --controller)")
    s.add_argument("--out", default=None, metavar="FILE.ssp",
                   help="the .ssp file, or a folder (existing, ending in /, or a name without a suffix; created) "
                        "for <species>[_native][_closed_loop].ssp (default: the current folder)")
    s.add_argument("--json", action="store_true", help="print what the package holds as JSON")
    s.set_defaults(func=cmd_ssp_build)

    s = fsub.add_parser("check", help="check an .ssp as libcosim would run it",
                        description="Read FILE (an SSP 1.0 package, glide's or hand-edited) as untrusted data and "
                                    "check what libcosim reads: SystemStructure.ssd, components that are FMI 2 "
                                    "co-simulation FMUs inside the package, connectors and connections against "
                                    "the FMUs' variables, one parameter set per component whose names, types and "
                                    "units are the FMU's (libcosim skips a wrong one with only a warning), the "
                                    "step. An error names the element. Exit status 2 on an error.\n\n"
                                    "JSON: as `glide ssp build --json`.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--json", action="store_true", help="print what the package holds as JSON")
    s.set_defaults(func=cmd_ssp_check)
