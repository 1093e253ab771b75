"""Python FMUs of one glide version share one runtime package (``glide_rt_<hash>``) in a process: the first
FMU loaded provides it, from its own folder, which a host such as fmpy deletes after the run. A later FMU
that needs a module the first did not import (the family FMU's ``reynolds``) then failed to load, and fmpy
returned two rows of zeros (found by a test order: any species FMU in fmpy, then a family FMU). Every
slave now imports every runtime module at load."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import sys, tempfile
from pathlib import Path
from fmpy import simulate_fmu
from glidecore.analysis.reynolds import family_of
from glidecore.analysis.reynolds_glide import GliderSize
from glidecore.fmu.build import build_fmu
from glidecore.fmu.family import build_family_fmu

tmp = Path(tempfile.mkdtemp())
fam = family_of(Path(sys.argv[1]))
family = build_family_fmu(fam, GliderSize(0.1, 0.0148, 0.1), tmp)
for fmi in (2, 3):  # a species FMU first, run and removed by fmpy
    r = simulate_fmu(str(build_fmu("snake", fmi, tmp / f"s{fmi}")), stop_time=1.0, output_interval=0.1)
    assert len(r) == 11, len(r)
r = simulate_fmu(str(family), stop_time=1.0, output_interval=0.1, output=["vx", "reynolds"])
assert len(r) == 11 and r["vx"][-1] != 0 and r["reynolds"][-1] > 0, r
print("OK")
"""


def test_a_family_fmu_loads_after_a_species_fmu_in_one_process(tmp_path):
    family = ROOT / "tests" / "data" / "solver_polars" / "family"
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(family)], capture_output=True, text=True, timeout=600,
                       cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.strip().endswith("OK"), (r.stdout[-2000:], r.stderr[-3000:])


def test_every_slave_imports_every_runtime_module_at_load():
    modules = {p.stem for p in (ROOT / "glidecore" / "runtime").glob("*.py")} - {"__init__"}
    for name in ("slave_fmi2.py", "slave_fmi3.py"):
        text = (ROOT / "fmu_src" / name).read_text(encoding="utf-8")
        imported = set()
        for line in re.findall(r"^\s*from GLIDE_RUNTIME import ([\w, ]+)", text, re.M):
            imported |= {m.split()[0] for m in line.split(",") if m.strip()}
        assert modules <= imported, (name, sorted(modules - imported))
