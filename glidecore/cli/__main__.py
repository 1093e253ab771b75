"""``python -m glidecore.cli``: the same as the ``glide`` command."""

import sys

from .main import main

sys.exit(main())
