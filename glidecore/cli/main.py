"""The ``glide`` command line: the parser and the entry point.

Errors in the input print one line ``glide: error: ...`` on stderr and exit
with status 2, without a traceback.
"""

from __future__ import annotations

import sys

from .. import __version__
from ..errors import GlideError
from . import commands, dynamics, figures, fmu, scenarios, sweep, uncertainty
from .common import Parser, data_argument

DESCRIPTION = """\
glide: non-equilibrium glide dynamics of animal gliders from their lift and
drag curves (Yeaton, Socha & Ross 2017). Angles on the command line are in
degrees; velocities and times are rescaled (dimensionless, eq 2.5-2.8 of the
paper) unless --physical is given.

A SPECIES is a registered id (see `glide species`) or a path to a .csv with
header alpha_deg,cl,cd, or to a species .toml file. The published data are
installed with glide; --data DIR (before or after the command) or $GLIDE_DATA
points at a folder of your own with the same layout."""


def build_parser() -> Parser:
    p = Parser(prog="glide", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"glide {__version__}")
    data_argument(p, top=True)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    commands.add_parsers(sub)
    dynamics.add_parsers(sub)
    figures.add_parsers(sub)
    fmu.add_parsers(sub)
    scenarios.add_parsers(sub)
    uncertainty.add_parsers(sub)
    sweep.add_parsers(sub)
    return p


def main(argv=None) -> int:
    """Run ``glide`` with ``argv`` (default: the process's arguments); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except GlideError as exc:
        print(f"glide: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `glide simulate ... --csv | head`
        return 0


def console() -> None:
    """The ``glide`` console script: :func:`main`, then exit around pythonfmu's teardown bug when an FMU ran
    (:mod:`glidecore.fmu.process_exit`)."""
    code = main()
    from ..fmu.process_exit import exit_process

    exit_process(code)
