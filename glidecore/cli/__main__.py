"""``python -m glidecore.cli``: the same as the ``glide`` command."""

from .main import console

console()
