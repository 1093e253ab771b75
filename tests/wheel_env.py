"""A wheel of the repository installed into a fresh virtual environment, for the wheel tests.

The environment borrows the test environment's third-party packages through a .pth file (so it needs no network
and takes seconds); glidecore itself comes from the wheel only. Every child process runs without PYTHONPATH and
GLIDE_DATA: a PYTHONPATH that names the repository (as when the suite runs from a copy of it) would make pip see
the checkout's own ``glide.egg-info`` as an installed glide and install nothing.
"""

import os
import subprocess
import sys
import venv
import zipfile
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def clean_env(**extra) -> dict:
    """``os.environ`` without PYTHONPATH and GLIDE_DATA, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k not in ("GLIDE_DATA", "PYTHONPATH")}
    env.update(extra)
    return env


@dataclass
class WheelEnv:
    wheel: Path
    names: list  # the wheel's members
    env_dir: Path
    python: Path


def install_wheel(tmp_path: Path) -> WheelEnv:
    """``pip wheel`` the repository into ``tmp_path/dist`` and install it into the fresh ``tmp_path/venv``."""
    env = clean_env()
    dist = tmp_path / "dist"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                        str(dist), str(REPO)], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    (whl,) = dist.glob("glide-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q", str(whl)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, env=env).stdout.strip()
    Path(site, "_outer_deps.pth").write_text("\n".join(p for p in sys.path if p.endswith("site-packages")) + "\n")
    return WheelEnv(whl, zipfile.ZipFile(whl).namelist(), env_dir, py)
