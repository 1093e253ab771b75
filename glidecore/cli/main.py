"""The ``glide`` command line: the parser and the entry point.

:func:`main` is the one place where exceptions become messages. Exit statuses:

* 0: done (also a bare ``glide``, which prints the list of commands); 1: the command ran but a check or task failed (scenarios, sweeps say which);
* 2: an error in the input or the environment, one line ``glide: error: ...`` on stderr and no
  traceback: bad input (:class:`~glidecore.errors.GlideError`), a file that cannot be written (a full
  disk, no permission), input nested too deeply to parse, or a job too large for memory;
* 3: an internal error (a bug in glide): one line naming it; ``GLIDE_DEBUG=1`` shows the traceback;
* 130: interrupted (Ctrl-C): one line; the files written so far are complete (every file is written
  under a temporary name and renamed into place).

Warnings (a corrupt cache entry rebuilt, angles that look like radians) are one line each,
``glide: warning: ...``.
"""

from __future__ import annotations

import logging
import os
import sys

from .. import __version__
from ..errors import GlideError
from . import (commands, design, dynamics, figures, fmu, modelica, pitch_history, reynolds, scenarios, ssp, sweep,
               uncertainty)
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
    """The ``glide`` argument parser: every command, each ``--help`` ending with its documentation page.

    Returns
    -------
    Parser
        An :class:`argparse.ArgumentParser` whose errors are one ``glide: error:`` line and exit status 2.
    """
    p = Parser(prog="glide", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"glide {__version__}")
    data_argument(p, top=True)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", title="commands",
                           description="`glide COMMAND --help` describes one; a bare `glide` prints this list")
    commands.add_parsers(sub)
    dynamics.add_parsers(sub)
    reynolds.add_parsers(sub)  # a Reynolds family where a species goes (after dynamics: it extends its parsers)
    figures.add_parsers(sub)
    reynolds.add_vpd_parsers(sub)  # a Reynolds family's VPD (after figures: it extends `glide vpd`)
    fmu.add_parsers(sub)
    reynolds.add_fmu_parsers(sub)  # a Reynolds family's FMU (after fmu: it extends `glide fmu build`)
    ssp.add_parsers(sub)
    modelica.add_parsers(sub)
    scenarios.add_parsers(sub)
    uncertainty.add_parsers(sub)
    sweep.add_parsers(sub)
    design.add_parsers(sub)
    pitch_history.add_parsers(sub)
    _docs_epilogs(p, sub)
    return p


#: the documentation page (glidecore.io.docs_links.PAGES) that each command's --help points at
COMMAND_DOCS = {"species": ("species",), "coefficients": ("species",), "simulate": ("dynamics", "python"),
                "kinematics": ("kinematics",), "report": ("reports",), "equilibria": ("dynamics",),
                "bifurcation": ("dynamics",), "linearize": ("dynamics",), "orbits": ("dynamics",),
                "basins": ("dynamics",), "manifolds": ("dynamics",), "vpd": ("vpd",), "figures": ("figures",),
                "fmu": ("fmu",), "ssp": ("toolchains",), "modelica": ("toolchains",), "scenarios": ("scenarios",),
                "uncertainty": ("uncertainty",), "sweep": ("sweeps",), "design": ("design",),
                "pitch-history": ("pitch-history",), "sizes": ("reynolds",)}


def _subcommands(parser):
    """The sub-parsers of ``parser`` (name -> parser), or {}."""
    import argparse

    for a in parser._actions:  # noqa: SLF001  argparse keeps its sub-parsers here only
        if isinstance(a, argparse._SubParsersAction):  # noqa: SLF001
            return dict(a.choices)
    return {}


def _docs_epilogs(top, sub) -> None:
    """Every command's ``--help`` ends with the documentation page it belongs to (and its sub-commands' too)."""
    from ..io.docs_links import docs_epilog

    top.epilog = docs_epilog("index", "cli")
    for name, parser in sub.choices.items():
        text = docs_epilog(*COMMAND_DOCS.get(name, ("cli",)))
        stack = [parser]
        while stack:
            q = stack.pop()
            q.epilog = text if not q.epilog else f"{q.epilog}\n\n{text}"
            stack.extend(_subcommands(q).values())


EXIT_ERROR, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 3, 130


class _Formatter(logging.Formatter):
    def format(self, record):
        return f"glide: {record.levelname.lower()}: {record.getMessage()}"


def _log_to_stderr() -> None:
    """glide's log warnings as one line each on stderr (unless the program configured logging itself)."""
    log = logging.getLogger("glidecore")
    if not log.handlers and not logging.getLogger().handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(_Formatter())
        log.addHandler(handler)
        log.setLevel(logging.WARNING)
        log.propagate = False


def _silence_stdout() -> None:
    """After stdout failed (a closed pipe, a full disk), point it at /dev/null, so that the interpreter's
    flush at exit does not fail a second time with a traceback."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


#: the longest error message printed (characters; the rest is counted, not shown)
MAX_MESSAGE = 2000


def _error(text: str, code: int = EXIT_ERROR) -> int:
    text = " ".join(str(text).splitlines())  # one line
    if len(text) > MAX_MESSAGE:
        text = f"{text[:MAX_MESSAGE]}... ({len(text) - MAX_MESSAGE:,} more characters)"
    print(f"glide: error: {text}", file=sys.stderr)
    return code


def main(argv=None) -> int:
    """Run ``glide`` with ``argv`` (default: the process's arguments); returns the exit status (see the
    module docstring)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare `glide` (or only --data): the commands, on stdout, and done
        parser.print_help()
        return 0
    _log_to_stderr()
    if os.environ.get("GLIDE_DEBUG", "") in ("", "0"):  # numpy's overflow notes are not messages for the user:
        import warnings  # a bad value is refused (or reported) in one line of glide's own

        warnings.simplefilter("ignore", RuntimeWarning)
    from ..io.interrupts import check, install

    install()  # a Ctrl-C that Python swallows (in a finalizer) is kept and raised at the next check
    try:
        code = args.func(args)
        check()  # ... at the latest here: the command exits 130 as for any Ctrl-C
        sys.stdout.flush()  # a write error of the output (a full disk) surfaces here, inside the handler
        return code
    except GlideError as exc:  # bad input (2); a run that failed on its way (RunFailedError: 1)
        return _error(str(exc), getattr(exc, "exit_status", EXIT_ERROR))
    except BrokenPipeError:  # e.g. `glide simulate ... --csv | head`
        _silence_stdout()
        return 0
    except KeyboardInterrupt:
        print("glide: interrupted; files written so far are complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # writing stdout or a file glide did not expect to fail (ENOSPC, EACCES, ...)
        _silence_stdout()
        where = f" {exc.filename!r}" if exc.filename else " the output"
        return _error(f"cannot write{where}: {exc.strerror or type(exc).__name__}")
    except MemoryError:
        return _error("out of memory: the job is too large for this machine; make it smaller (glide estimates "
                      "large jobs first: see the docs, Security and limits)")
    except RecursionError:
        return _error("the input is nested too deeply to be processed")
    except Exception as exc:  # noqa: BLE001  a bug: one line, the traceback on request
        if os.environ.get("GLIDE_DEBUG", "") not in ("", "0"):
            raise
        return _error(f"internal error (a bug in glide, please report it with the command): "
                      f"{type(exc).__name__}: {str(exc)[:300]}; GLIDE_DEBUG=1 shows the traceback", EXIT_INTERNAL)


def console() -> None:
    """The ``glide`` console script: :func:`main`, then exit around pythonfmu's teardown bug when an FMU ran
    (:mod:`glidecore.fmu.process_exit`)."""
    code = main()
    from ..fmu.process_exit import exit_process

    exit_process(code)
