import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glidecore.datadir import DEFAULT_DATA_DIR, resolve_data_dir

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def data_dir() -> Path:
    # The published data must be there (CI has ../shared/data): a missing folder fails loudly.
    return resolve_data_dir()


@pytest.fixture
def run_cli():
    """Run the real console entry point in a subprocess; returns CompletedProcess."""

    def run(*args, env=None, cwd=None):
        e = dict(os.environ)
        if env:
            e.update(env)
        return subprocess.run([sys.executable, "-m", "glidecore.cli", *map(str, args)], capture_output=True,
                              text=True, env=e, cwd=cwd or REPO)

    return run


def rad(deg):
    return np.deg2rad(deg)


#: every built-in species plus two individual trials (figure 7(d), (e))
ALL_SPECIES = ("squirrel", "snake", "chukar", "sugar_glider", "dragonfly", "flying_fish", "constant",
               "kinematic_squirrel", "squirrel_trial_22", "squirrel_trial_54")
_MODELS: dict = {}


def model(sid):
    """Coefficient model of a species, built once per test session."""
    from glidecore.species import get_species

    if sid not in _MODELS:
        _MODELS[sid] = get_species(sid).coefficients()
    return _MODELS[sid]
