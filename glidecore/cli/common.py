"""Pieces every ``glide`` subcommand shares: the parser class, JSON/CSV output, and argument conversions.

The command modules import this one and nothing of each other.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys

import numpy as np

from ..errors import ParameterError

#: a negative number as argparse should take it: -1, -1.5, -.5, -1e9, -2.5E-3, -inf, -nan
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

UNITS = ("Angles in degrees, velocities and times rescaled (eq 2.5-2.8); eigenvalues are [re, im] in "
         "1/(rescaled time).")


class Parser(argparse.ArgumentParser):
    """argparse with values like ``-1e9`` and ``-inf`` taken as numbers, not as options."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER


def data_argument(parser, top: bool = False) -> None:
    """``--data DIR``: on the top-level parser it sets the default; on a subcommand it overrides it only
    when given (so ``glide --data DIR CMD`` and ``glide CMD --data DIR`` both work)."""
    parser.add_argument("--data", metavar="DIR", default=None if top else argparse.SUPPRESS,
                        help="data folder with the layout of the published data (default: $GLIDE_DATA, else "
                             "the data installed with glide)")


def force_argument(parser) -> None:
    """``--force``: run a job larger than glide's size limits (glidecore.io.limits; also GLIDE_FORCE=1)."""
    parser.add_argument("--force", action="store_true",
                        help="run even if the job is larger than glide's size limits (docs: Security and limits)")


def executor_arguments(parser) -> None:
    """--workers, --scheduler, --serial and --json of the commands that run on Dask (uncertainty, sweep)."""
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="workers of the local Dask cluster (default: one per core)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (no local cluster)")
    parser.add_argument("--serial", action="store_true",
                        help="no Dask: everything in this process (a sweep's user-function tasks still run each "
                             "in a child process, for their timeout)")
    parser.add_argument("--json", action="store_true", help="machine-readable output (keys in the description)")


def executor_of(args) -> str:
    """'serial' or 'dask' from --serial; --workers checked, and --workers or --scheduler with --serial (or
    --workers with --scheduler) refused rather than ignored."""
    from ..analysis.tasks import check_executor

    executor = "serial" if args.serial else "dask"
    check_executor(executor, args.workers, args.scheduler, flags=True)
    return executor


def dump(obj) -> str:
    """JSON text of ``obj`` for ``--json`` (glidecore.io.jsonfile: numpy types as plain numbers and lists,
    NaN and infinities as null)."""
    from ..io.jsonfile import dumps

    return dumps(obj, indent=2)


def write_csv(columns: dict, out=None) -> None:
    """Columns as CSV with a header row, numbers to 10 significant digits."""
    out = out or sys.stdout
    w = csv.writer(out, lineterminator="\n")
    w.writerow(list(columns))
    for row in zip(*columns.values()):
        w.writerow([f"{float(v):.10g}" for v in row])


def pitch_rad(deg: float, flag: str = "--pitch") -> float:
    """Pitch in degrees from the command line -> radians, with a clear error for impossible values."""
    from ..checks import pitch_deg

    return float(np.deg2rad(pitch_deg(deg, flag)))


def whole(value: int, flag: str, least: int = 1) -> int:
    """A count from the command line, or a clear error."""
    if value < least:
        raise ParameterError(f"{flag} {value}: give a whole number >= {least}")
    return value


def curve_notes(sp, data_dir=None) -> tuple[dict | None, list[str]]:
    """(the species' :meth:`~glidecore.species.Species.curves` or None, the lines that say which curves are
    analysed and where a solver left gaps) for a solver polar or a finite wing; (None, []) otherwise."""
    summary_needed = sp.recipe is not None and (sp.recipe.kind == "polar" or sp.recipe.wing)
    if not summary_needed:
        return None, []
    curves = sp.curves(data_dir)
    lines = []
    pol = sp.solver_polar(data_dir)
    if pol is not None:
        m = pol.metadata()
        cond = ", ".join(f"{k} {v:g}" for k, v in (("Re", m["reynolds"]), ("Mach", m["mach"]), ("Ncrit", m["ncrit"]))
                         if v is not None)
        what = f"{m['tool']}{' ' + m['version'] if m['version'] else ''}"
        lines.append(f"curves: {curves['analysed']} from {m['file']} ({what} polar of {m['airfoil']}"
                     f"{', ' + cond if cond else ''}; data kind computed)"
                     + ("" if m["polar_type"] in (None, 1) else f"; the header's Re is {m['reynolds_meaning']}"))
    else:
        lines.append(f"curves: {curves['analysed']}")
    lines += [f"note: {n}" for n in curves["notes"]]
    return curves, lines


def gap_at(curves, alpha_deg: float):
    """The [lo, hi] (degrees of the curves analysed) of the solver gap ``alpha_deg`` lies in, or None."""
    for g in (curves or {}).get("gaps", []):
        lo, hi = g["model_deg"]
        if lo < alpha_deg < hi:
            return [lo, hi]
    return None


def model_of(args):
    """(Species, coefficient model) of ``args.species`` in ``args.data``."""
    from ..species import get_species

    sp = get_species(args.species)
    return sp, sp.coefficients(args.data)
