"""Where the data live.

glide ships the published data (coefficients, kinematics, scaling, and their
README with provenance and citations) inside the package, in
``glidecore/data/``. The data folder is the first of:

1. the ``data_dir=`` argument of the API (``--data DIR`` on the command line);
2. the ``GLIDE_DATA`` environment variable;
3. the copy installed with the package (:data:`PACKAGE_DATA_DIR`).

A user's own folder must have the same layout (``coefficients/...``,
``kinematics/...``, ``scaling/epsilon.csv``) for the built-in species to find
their files in it.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from ..errors import DataDirectoryError

ENV_VAR = "GLIDE_DATA"
#: the published data installed with the package
PACKAGE_DATA_DIR = Path(str(resources.files("glidecore") / "data"))


def resolve_data_dir(data_dir: str | os.PathLike | None = None) -> Path:
    """Return the data folder, or raise DataDirectoryError naming the places looked at.

    Parameters
    ----------
    data_dir : path-like, optional
        Explicit folder. When given it must exist: an explicit choice never
        falls back silently to another folder.

    Returns
    -------
    pathlib.Path
        In this order: ``data_dir`` when given, else the folder of the ``GLIDE_DATA`` environment variable
        when set, else the data installed with the package.

    Raises
    ------
    DataDirectoryError
        When ``data_dir`` or ``GLIDE_DATA`` names a folder that does not exist, or when neither is given
        and the installed data are missing.
    """
    if data_dir is not None:
        p = Path(data_dir).expanduser()
        if p.is_dir():
            return p
        raise DataDirectoryError(
            f"data folder {str(p)!r} given as data_dir/--data does not exist; pass an existing folder, "
            f"or leave it out to use the data installed with glide"
        )
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser()
        if p.is_dir():
            return p
        raise DataDirectoryError(
            f"data folder {env!r} from the {ENV_VAR} environment variable does not exist; fix it, or unset "
            f"{ENV_VAR} to use the data installed with glide"
        )
    if PACKAGE_DATA_DIR.is_dir():
        return PACKAGE_DATA_DIR
    raise DataDirectoryError(
        f"the data installed with glide are missing ({PACKAGE_DATA_DIR}): reinstall glide, or give a data "
        f"folder with --data DIR / data_dir= or the {ENV_VAR} environment variable "
        "(the 'constant' species needs no data)"
    )


def relative_name(path, *bases) -> str:
    """``path`` relative to the first of ``bases`` that contains it, else its base name (for reports and JSON).

    Reports and JSON never show an absolute path of the machine they were made on.
    """
    p = Path(path)
    for base in bases:
        if base is None:
            continue
        try:
            return p.resolve().relative_to(Path(base).resolve()).as_posix()
        except ValueError:
            continue
    return p.name if p.is_absolute() else p.as_posix()
