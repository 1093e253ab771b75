"""A golden dump of what glide prints for 7 species, to check that a refactor changes no output.

Runs the command line (in this interpreter's environment, from the checkout on ``sys.path``) for the
six airfoil/whole-animal species of the paper and the kinematic squirrel, and writes every command's
standard output, one section per command, to OUT (default ``golden.txt``). Timing fields of JSON
outputs (``seconds`` and friends) and the glide version are blanked; nothing else is.

usage, from the repository root::

    GLIDE_KERNELS=0 python tests/golden_dump.py before.txt     # on the old code
    GLIDE_KERNELS=0 python tests/golden_dump.py after.txt      # on the new code
    cmp before.txt after.txt                                    # byte-identical with the kernels off

With the kernels on, compare the two dumps by ``python tests/golden_dump.py --compare A B``, which
checks that every number agrees within the relative tolerance ``--rtol`` (default 1e-9) and every
other token exactly.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import re
import sys
from pathlib import Path

SPECIES = ("squirrel", "snake", "chukar", "sugar_glider", "dragonfly", "flying_fish", "kinematic_squirrel")
PITCH_DEG = {"squirrel": -10, "snake": -5, "chukar": -15, "sugar_glider": -5, "dragonfly": -5,
             "flying_fish": -5, "kinematic_squirrel": 0}
TIMING_KEYS = {"seconds", "start_seconds", "evaluations_per_second", "glide_version", "elapsed_s",
               "wall_seconds", "cpu_seconds", "version"}


def commands():
    """The command lines of the dump, as (title, argv) pairs."""
    out = []
    for sp in SPECIES:
        p = str(PITCH_DEG[sp])
        out += [
            (f"coefficients {sp}", ["coefficients", sp, "--json", "--step", "5"]),
            (f"equilibria {sp}", ["equilibria", sp, "--pitch", p, "--json"]),
            (f"bifurcation {sp}", ["bifurcation", sp, "--json", "--samples", "80"]),
            (f"linearize {sp}", ["linearize", sp, "--json", "--n", "12"]),
            (f"manifolds {sp}", ["manifolds", sp, "--pitch", p, "--json", "--every", "50"]),
            (f"vpd {sp}", ["vpd", sp, "--pitch", p, "--json", "--no-orbits", "--grid", "11", "--n-edge", "4"]),
            (f"simulate {sp}", ["simulate", sp, "--pitch", p, "--v0", "1.0", "-0.2", "--t-max", "5"]),
        ]
    out.append(("pitch-history 8", ["pitch-history", "8", "--json"]))
    return out


def _scrub(obj):
    if isinstance(obj, dict):
        return {k: (None if k in TIMING_KEYS else _scrub(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_scrub(v) for v in obj]
    return obj


def run(argv):
    """Standard output and exit status of ``glide ARGV`` run in this process."""
    from glidecore.cli.main import main

    buf = io.StringIO()
    err = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse and the error exit
            rc = exc.code
    text = buf.getvalue()
    try:
        text = json.dumps(_scrub(json.loads(text)), indent=1, sort_keys=True)
    except ValueError:
        text = re.sub(r"\d+(\.\d+)? ?(s|ms) (wall|elapsed)", "<time>", text)
    return rc, text


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def compare(a: str, b: str, rtol: float) -> list[str]:
    """Lines of A and B that differ beyond ``rtol`` in a number or at all in other text."""
    bad = []
    la, lb = a.splitlines(), b.splitlines()
    if len(la) != len(lb):
        bad.append(f"line counts differ: {len(la)} != {len(lb)}")
    for i, (x, y) in enumerate(zip(la, lb)):
        if x == y:
            continue
        if NUMBER.sub("#", x) != NUMBER.sub("#", y):
            bad.append(f"{i + 1}: {x!r} != {y!r}")
            continue
        for u, v in zip(NUMBER.findall(x), NUMBER.findall(y)):
            fu, fv = float(u), float(v)
            if not math.isclose(fu, fv, rel_tol=rtol, abs_tol=rtol):
                bad.append(f"{i + 1}: {u} != {v}")
                break
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="golden.txt")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    if args.compare:
        bad = compare(Path(args.compare[0]).read_text(), Path(args.compare[1]).read_text(), args.rtol)
        print("\n".join(bad[:50]) or "the dumps agree")
        return 1 if bad else 0
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout, not an installed glide
    parts = []
    for title, argv_ in commands():
        print(title, file=sys.stderr, flush=True)
        rc, text = run(argv_)
        parts.append(f"=== {title} (exit {rc})\n{text}\n")
    Path(args.out).write_text("".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
