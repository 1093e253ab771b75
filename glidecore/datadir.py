"""Where the published data live.

The data are never copied into the repository; they are read at run time from
the first of these that exists:

1. the ``data_dir=`` argument of the API (``--data DIR`` on the command line);
2. the ``GLIDE_DATA`` environment variable;
3. ``../shared/data`` beside the repository root.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import DataDirectoryError

ENV_VAR = "GLIDE_DATA"
REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_DATA_DIR = REPO_ROOT.parent / "shared" / "data"


def resolve_data_dir(data_dir: str | os.PathLike | None = None) -> Path:
    """Return the data folder, or raise DataDirectoryError naming all three places.

    Parameters
    ----------
    data_dir : path-like, optional
        Explicit folder. When given it must exist: an explicit choice never
        falls back silently to another folder.
    """
    if data_dir is not None:
        p = Path(data_dir).expanduser()
        if p.is_dir():
            return p
        raise DataDirectoryError(
            f"data folder {str(p)!r} given as data_dir/--data does not exist; "
            f"pass an existing folder, set {ENV_VAR}, or place the data at {DEFAULT_DATA_DIR}"
        )
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser()
        if p.is_dir():
            return p
        raise DataDirectoryError(
            f"data folder {env!r} from the {ENV_VAR} environment variable does not exist; "
            f"fix or unset {ENV_VAR}, pass --data DIR / data_dir=, or place the data at {DEFAULT_DATA_DIR}"
        )
    if DEFAULT_DATA_DIR.is_dir():
        return DEFAULT_DATA_DIR
    raise DataDirectoryError(
        "no data folder found: looked for (1) --data DIR / data_dir=, (2) the "
        f"{ENV_VAR} environment variable, (3) {DEFAULT_DATA_DIR}; "
        "give one of them (the 'constant' species needs no data)"
    )
