"""Write the solver polars of glide's reader tests (issue 33) in the exact layouts of XFOIL 6.99 and XFLR5 6.61.

    python tests/data/solver_polars/make_solver_polars.py     (needs aerosandbox 4.2 with neuralfoil)

The numbers are NeuralFoil's (AeroSandbox 4.2.10, default model) at the stated Reynolds number, Mach 0, and
Ncrit 9: CL, CD, CM, Top_Xtr, Bot_Xtr, Cpmin. The columns NeuralFoil does not give are filled for the layout
alone: CDp = 0.4 CD, Chinge = 0, XCp = 0.25 - CM/CL (0 where |CL| < 0.05), XFLR5 6.61's two extra numbers 0.
The layouts (header lines, column names, Fortran field widths F8.3 F9.4 F10.5 ...) are those the programs
write (XFOIL's POLWRIT, XFLR5's Polar export), and the files keep what real output has:

* ``naca0012_xfoil699.pol``: XFOIL 6.99, NACA 0012, Re 2e5; swept 0 to 15 deg and then 0 to -5 deg (the
  order XFOIL appends them in, alpha 0 written twice), with 10.5, 11.0 and 11.5 deg not converged (absent).
* ``sd7003_xflr5_661.txt``: XFLR5 v6.61, SD7003, Re 1e5, T1, 12 numbers per row under 10 column names, 6.5
  deg not converged; trailing blank lines.
* ``family/``: SD7003 XFLR5 6.61 T1 polars at Re 6e4, 1e5, 2e5 (file names as XFLR5 exports them) and the
  airfoil's coordinates ``sd7003.dat`` (not a polar: a family skips it).
* ``sd7003_t2.txt``: an XFLR5 T2 polar (fixed Re sqrt(CL) = 1e5).
* ``naca0012_neuralfoil.csv``: what an AeroSandbox user saves with pandas (an unnamed index column, alpha,
  Re, mach and NeuralFoil's outputs), at Re 1e5 and 2e5: a family in one file.
"""

from pathlib import Path

import aerosandbox as asb
import numpy as np

HERE = Path(__file__).parent


def aero(name, alpha, re):
    r = asb.Airfoil(name).get_aero_from_neuralfoil(alpha=np.asarray(alpha, float), Re=re, mach=0.0)
    return {k: np.asarray(r[k], float) for k in ("CL", "CD", "CM", "Top_Xtr", "Bot_Xtr", "Cpmin",
                                                  "analysis_confidence")}


def xcp(cl, cm):
    return np.where(np.abs(cl) < 0.05, 0.0, 0.25 - cm / np.where(np.abs(cl) < 0.05, 1.0, cl))


def header(first, name, re, kind=1):
    types = {1: " 1 1 Reynolds number fixed          Mach number fixed         ",
             2: " 2 2 Reynolds number ~ 1/sqrt(CL)   Mach number ~ 1/sqrt(CL)  "}
    return [first, " ", f" Calculated polar for: {name:<50s}", " ", types[kind], " ",
            " xtrf =   1.000 (top)        1.000 (bottom)  ",
            f" Mach = {0.0:7.3f}     Re = {re / 1e6:9.3f} e 6     Ncrit = {9.0:7.3f}", " "]


def xfoil(path, name, re, alphas):
    lines = [" "] + header("       XFOIL         Version 6.99", name, re)
    lines += ["   alpha    CL        CD       CDp       CM     Top_Xtr  Bot_Xtr",
              "  ------ -------- --------- --------- -------- -------- --------"]
    r = aero(name.replace(" ", "").lower(), alphas, re)
    for i, a in enumerate(alphas):
        lines.append(f"{a:8.3f}{r['CL'][i]:9.4f}{r['CD'][i]:10.5f}{0.4 * r['CD'][i]:10.5f}{r['CM'][i]:9.4f}"
                     f"{r['Top_Xtr'][i]:9.4f}{r['Bot_Xtr'][i]:9.4f}")
    path.write_text("\n".join(lines) + "\n")


def xflr5(path, name, re, alphas, kind=1):
    lines = header("xflr5 v6.61", name, re, kind)
    lines += ["  alpha     CL        CD       CDp       Cm    Top Xtr Bot Xtr   Cpmin    Chinge    XCp    ",
              " ------- -------- --------- --------- -------- ------- ------- -------- --------- ---------"]
    r = aero(name.lower(), alphas, re)
    x = xcp(r["CL"], r["CM"])
    for i, a in enumerate(alphas):
        lines.append(f"{a:8.3f}{r['CL'][i]:9.4f}{r['CD'][i]:10.5f}{0.4 * r['CD'][i]:10.5f}{r['CM'][i]:9.4f}"
                     f"{r['Top_Xtr'][i]:8.4f}{r['Bot_Xtr'][i]:8.4f}{r['Cpmin'][i]:9.4f}{0.0:9.4f}{0.0:9.4f}"
                     f"{0.0:9.4f}{x[i]:9.4f}")
    path.write_text("\n".join(lines) + "\n\n\n")


up = [a for a in np.arange(0.0, 15.01, 0.5) if a not in (10.5, 11.0, 11.5)]
xfoil(HERE / "naca0012_xfoil699.pol", "NACA 0012", 2e5, up + list(np.arange(0.0, -5.01, -0.5)))
grid = np.arange(-4.0, 12.01, 0.5)
xflr5(HERE / "sd7003_xflr5_661.txt", "SD7003", 1e5, [a for a in grid if a != 6.5])
(HERE / "family").mkdir(exist_ok=True)
for re in (6e4, 1e5, 2e5):
    xflr5(HERE / "family" / f"SD7003_T1_Re{re / 1e6:.3f}_M0.00_N9.0.txt", "SD7003", re, grid)
coords = asb.Airfoil("sd7003").coordinates
(HERE / "family" / "sd7003.dat").write_text("SD7003\n" + "".join(f" {x:.6f}  {y:.6f}\n" for x, y in coords[::4]))
xflr5(HERE / "sd7003_t2.txt", "SD7003", 1e5, np.arange(0.0, 8.01, 1.0), kind=2)
rows = ["," + ",".join(["alpha", "Re", "mach", "analysis_confidence", "CL", "CD", "CM", "Top_Xtr", "Bot_Xtr"])]
i = 0
for re in (1e5, 2e5):
    a = np.arange(-4.0, 14.01, 1.0)
    r = aero("naca0012", a, re)
    for j, x in enumerate(a):
        rows.append(f"{i},{x},{re},0.0,{r['analysis_confidence'][j]},{r['CL'][j]},{r['CD'][j]},{r['CM'][j]},"
                    f"{r['Top_Xtr'][j]},{r['Bot_Xtr'][j]}")
        i += 1
(HERE / "naca0012_neuralfoil.csv").write_text("\n".join(rows) + "\n")
