"""The io layer: where the data live and strict readers of the data files.

Nothing here knows about species or dynamics; every reader raises
:class:`~glidecore.errors.DataFileError` naming the file and what is wrong.
"""

from .datadir import ENV_VAR, PACKAGE_DATA_DIR, relative_name, resolve_data_dir

__all__ = ["ENV_VAR", "PACKAGE_DATA_DIR", "relative_name", "resolve_data_dir"]
