"""What a species page says of the species itself: its kind, how a command line names it, and the provenance
of its page (its data files and their SHA-256, the recipe, glide's version, the commands that recompute it)."""

from __future__ import annotations

import datetime as _dt
import hashlib
import math
import shlex
from pathlib import Path

from .. import __version__


DEG = 180.0 / math.pi

KIND_TEXT = {"airfoil": "airfoil or wing model in a wind tunnel", "whole animal": "whole animal in a wind tunnel",
             "kinematics": "kinematic: coefficients derived from filmed glides (paper SI section 4)",
             "constant": "constant coefficients (paper SI section 3)"}


def is_trial(sp) -> bool:
    """A single filmed trial of the kinematic squirrel (grouped under it on the index)."""
    return sp.kinematics is not None and sp.trial is not None


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def command_name(sp) -> str:
    """How a command line names the species: a built-in by its id, a user's species by its file's name (the
    commands run in the file's folder; a page never shows a path of the machine it was made on), quoted for
    a shell."""
    return shlex.quote(sp.id if sp.file is None else sp.file.name)


def provenance(sp, data_dir=None) -> dict:
    summary = sp.as_dict(data_dir)
    files = [{"name": n, "sha256": _file_sha256(p)} for n, p in zip(summary["files"], sp.data_files(data_dir))]
    data = [] if data_dir is None else ["--data", str(data_dir)]
    d = " ".join(data)
    d = (" " + d) if d else ""
    # a user's species is named by its file (relative to where the report was made, else its name), which
    # every command accepts; a built-in by its id
    name = command_name(sp)
    cmds = [f"glide coefficients {name}{d}", f"glide bifurcation {name}{d}",
            f"glide equilibria {name} --pitch 0{d}", f"glide vpd {name} --pitch 0 --out {sp.id}_vpd.svg{d}",
            f"glide linearize {name}{d}", f"glide fmu build {name}{d}",
            f"glide report {name}{d}"]
    return {"files": files, "recipe": summary["recipe"], "version": __version__,
            "user_file": None if sp.file is None else sp.file.name,
            "user_file_sha256": None if sp.file is None else _file_sha256(sp.file),
            "computed": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "commands": cmds}
