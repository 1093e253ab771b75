"""Make the planted-truth polars of the bifurcation-evidence study (issue 29) with AeroSandbox + NeuralFoil.

Run once, with NeuralFoil installed (its network weights ship inside the wheel; no network is needed)::

    pip install --no-deps "aerosandbox==4.2.*" "neuralfoil==0.3.*" "dill>=0.4"
    python tests/data/planted/make_planted_polars.py

Six airfoils at two Reynolds numbers, Mach 0, NeuralFoil's default model size, angle of attack -10 to 60 deg:
``<airfoil>_re<Re>_1deg.csv`` every 1 deg and ``<airfoil>_re<Re>_0.1deg.csv`` every 0.1 deg. NeuralFoil
evaluates every angle on its own, so the 1-deg polar is the 0.1-deg polar at whole degrees (the script checks
that). The tests read the CSVs and never need NeuralFoil (tests/test_evidence.py).
"""

from pathlib import Path

import aerosandbox as asb
import numpy as np

HERE = Path(__file__).parent
AIRFOILS = ("naca0012", "naca4412", "naca2412", "e387", "sd7003", "clarky")
REYNOLDS = (7e4, 2e5)


def polar(airfoil, re, step):
    a = np.round(np.arange(-10.0, 60.0 + step / 2, step), 6)
    r = asb.Airfoil(airfoil).get_aero_from_neuralfoil(alpha=a, Re=re, mach=0.0)
    return a, np.asarray(r["CL"], float), np.asarray(r["CD"], float)


def write(path, a, cl, cd):
    rows = "".join(f"{x:.6g},{l:.7f},{d:.7f}\n" for x, l, d in zip(a, cl, cd))
    path.write_text("alpha_deg,cl,cd\n" + rows)


if __name__ == "__main__":
    for name in AIRFOILS:
        for re in REYNOLDS:
            stem = f"{name}_re{re:.0e}".replace("+0", "")
            coarse, fine = polar(name, re, 1.0), polar(name, re, 0.1)
            whole = np.isin(np.round(fine[0], 6), coarse[0])
            assert np.allclose(fine[1][whole], coarse[1], atol=1e-9) and np.allclose(fine[2][whole], coarse[2], atol=1e-9)
            write(HERE / f"{stem}_1deg.csv", *coarse)
            write(HERE / f"{stem}_0.1deg.csv", *fine)
            print(stem)
