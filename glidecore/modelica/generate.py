"""The Modelica text of one species' glide library: coefficient functions, the glider model, two examples.

Everything numeric comes from :func:`glidecore.fmu.spec.model_spec`, the table every glide FMU is built
from: the coefficient tables are the exact piecewise polynomials of :mod:`glidecore.runtime.tables` that the
native FMU carries (``glide_model.h``), written as Modelica real literals (``repr`` of each double, which
reads back as the same double), and evaluated the way the native FMU evaluates them:

* the piece i with ``breaks[i] <= alpha < breaks[i + 1]`` (the end pieces continue past the first and last
  breakpoints), found by comparisons only: a balanced binary tree of ``if``-expressions over the interior
  breakpoints, so the depth is ceil(log2(pieces)) and no ``for`` loop or array index is needed (pymoca has
  no ``for`` loops in functions);
* Horner's rule in ``alpha - breaks[i]``, highest power first, the same operations in the same order as
  ``glide_piecewise`` in ``fmu_src/native/glide_core.h``;
* derivatives: the coefficient rows differentiated as :class:`glidecore.runtime.tables.Piecewise` does
  (``c_j * (n - j)``, the same doubles as the native FMU's ``glide_coefficient``).

The tables are there twice, from the same code: as the functions ``Coefficients.CL``, ``CD`` (and the
derivatives ``dCL`` ... ``d2CD``), and as the blocks ``Coefficients.Lift``, ``Drag`` that ``Glider``
instantiates: pymoca's CasADi backend names a CasADi Function after the Modelica function's full name, and
CasADi refuses a name with dots, so pymoca cannot call any function that lies in a package (nor refer to a
package constant from a model); blocks and literals it compiles as they are. The glide angle
``-atan2(vz, vx)`` is three Newton steps on ``sin`` and ``cos`` from the nearest multiple of pi/4 (pymoca
has neither ``atan`` nor ``atan2``: CasADi calls it ``arctan``), equal to atan2 to rounding. No Modelica
Standard Library: units are ``unit``/``displayUnit`` attributes on plain ``Real`` declarations.

Text from a species file (name, source, note, file names) reaches the file only through
:func:`glidecore.io.escape.modelica_string` (HTML-escaped first where it goes into a documentation page);
identifiers are made from the checked species id (``-`` becomes ``_``).
"""

from __future__ import annotations

import html
import math
import re

from .. import __version__
from ..io.escape import modelica_string

PAPER = ("Yeaton IJ, Socha JJ, Ross SD (2017) Global dynamics of non-equilibrium gliding in animals. "
         "Bioinspiration &amp; Biomimetics 12:026013")


#: the line of package.mo that names the species id it was written for (two ids may share a package name)
ID_LINE = "// glide species id: "


def package_name(species_id: str) -> str:
    """The Modelica package name of a species: ``Glide_`` and the checked id with every character outside
    ``[A-Za-z0-9_]`` (a checked id can only have ``-``) replaced by ``_``."""
    return "Glide_" + re.sub(r"[^A-Za-z0-9_]", "_", str(species_id))


def real(x: float) -> str:
    """A Modelica real literal that reads back as exactly the double ``x`` (finite only)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"no Modelica literal for {x!r}")
    text = repr(x)
    return text if any(c in text for c in ".e") else text + ".0"


def derivative_rows(rows: list, nu: int) -> list:
    """The coefficient rows of the ``nu``-th derivative (highest power first), as Piecewise and the native
    FMU compute them: each differentiation multiplies ``c_j`` by ``(n - j)`` and drops the constant."""
    for _ in range(nu):
        rows = [[r[j] * (len(r) - 1 - j) for j in range(len(r) - 1)] or [0.0] for r in rows]
    return rows


def horner(row: list, var: str, brk: float) -> str:
    """``sum_j row[j] (var - brk)^(k - j)`` by Horner's rule, highest power first."""
    # a - b as the native FMU computes it (b = -0.0 included: a - (-0.0) is a + 0.0)
    x = f"({var} - {real(brk)})" if math.copysign(1.0, brk) > 0 else f"({var} + {real(-brk)})"
    s = real(row[0])
    for c in row[1:]:
        # s*x + c; s*x - |c| is the same double for c < 0 (and for c = -0.0)
        s = f"({s}*{x} {'-' if math.copysign(1.0, c) < 0 else '+'} {real(abs(c))})"
    return s


def piece_tree(breaks: list, rows: list, var: str, indent: str) -> str:
    """The piecewise polynomial as a balanced binary tree of if-expressions over the interior breakpoints.

    Piece i covers ``breaks[i] <= var < breaks[i + 1]``; piece 0 also everything below, the last piece
    everything above (bisect_right - 1, clamped: the native FMU's ``glide_piecewise``).
    """

    def tree(lo: int, hi: int, depth: int) -> str:
        if hi - lo == 1:
            return horner(rows[lo], var, breaks[lo])
        mid = (lo + hi) // 2
        pad = indent + "  " * (depth + 1)
        return (f"(if {var} < {real(breaks[mid])} then\n{pad}{tree(lo, mid, depth + 1)}\n"
                f"{pad[:-2] or pad}else\n{pad}{tree(mid, hi, depth + 1)})")

    return tree(0, len(rows), 0)


def _text(value) -> str:
    """A user text for an HTML documentation page (escaped for HTML; the page goes through
    modelica_string as a whole)."""
    return html.escape(str(value if value is not None else ""), quote=True)


def _deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


# --- the pieces of the package ---------------------------------------------------------------------------

def _held(co: dict, op: str) -> str:
    """``alphaHeld := alpha held in the data range`` (``op`` is ``:=`` or ``=``; bounds as literals)."""
    lo, hi = real(co["alpha_min"]), real(co["alpha_max"])
    return f"alphaHeld {op} if alpha < {lo} then {lo} elseif alpha > {hi} then {hi} else alpha;"


def _coefficients(co: dict, bounded: bool) -> str:
    """package Coefficients: the blocks Lift and Drag (what Glider uses), the functions CL, CD (held at the
    range's ends) and dCL, dCD, d2CL, d2CD (the tables' derivatives, end pieces continued)."""
    out = ['  package Coefficients "CL(alpha), CD(alpha) and their derivatives: the exact piecewise '
           'polynomials of the native FMU, as blocks and as functions"']
    held = "alphaHeld" if bounded else "alpha"
    for block, name, key in (("Lift", "CL", "lift"), ("Drag", "CD", "drag")):
        breaks, rows = co[key]["breaks"], co[key]["coeffs"]
        degree = len(rows[0]) - 1
        what = f"{len(rows)} piece{'s' if len(rows) != 1 else ''} of degree {degree}"
        hold = ("held at the nearest end of the data range outside it" if bounded
                else "constant coefficients: no data range")
        # the block (Glider uses it: pymoca's CasADi backend cannot call a function that lies in a package)
        out += [f'    block {block} "{name}(alpha) as a block ({what}, {hold}): the table of the function {name}"',
                '      input Real alpha(unit = "rad", displayUnit = "deg") "angle of attack";',
                f'      output Real c(unit = "1") "{name}(alpha)";']
        if bounded:
            out += ["    protected", '      Real alphaHeld(unit = "rad") "alpha held in the data range";',
                    "    equation", f"      {_held(co, '=')}"]
        else:
            out.append("    equation")
        out += [f"      c = {piece_tree(breaks, rows, held, '      ')};", f"    end {block};", ""]
        # the functions
        out += [f'    function {name} "{name}(alpha) ({what}, {hold})"',
                '      input Real alpha(unit = "rad", displayUnit = "deg") "angle of attack";',
                f'      output Real c(unit = "1") "{name}";']
        if bounded:
            out += ["    protected", '      Real alphaHeld(unit = "rad") "alpha held in the data range";',
                    "    algorithm", f"      {_held(co, ':=')}"]
        else:
            out.append("    algorithm")
        out += [f"      c := {piece_tree(breaks, rows, held, '      ')};", f"    end {name};", ""]
        for nu in (1, 2):
            fname = ("d" if nu == 1 else "d2") + name
            unit = "1/rad" if nu == 1 else "1/rad2"
            out += [f'    function {fname} "{"first" if nu == 1 else "second"} derivative of the {key} table with '
                    f'respect to alpha (end pieces continued: inside the data range the {"" if nu == 1 else "second "}'
                    f'derivative of {name})"',
                    '      input Real alpha(unit = "rad", displayUnit = "deg") "angle of attack";',
                    f'      output Real c(unit = "{unit}") "{"d" if nu == 1 else "d2"}{name}/dalpha'
                    f'{"" if nu == 1 else "2"}";',
                    "    algorithm",
                    f"      c := {piece_tree(breaks, derivative_rows(rows, nu), 'alpha', '      ')};",
                    f"    end {fname};", ""]
    out.append("  end Coefficients;")
    return "\n".join(out)


#: tan(pi/8): below it, the direction is nearer to an axis than to a diagonal
TAN_PI_8 = "0.41421356237309503"


def newton_angle(op: str, indent: str, names=("b", "g0", "g1", "g2", "gamma")) -> str:
    """The glide angle -atan2(vz, vx) without atan (pymoca has neither atan nor atan2): the nearest multiple
    of pi/4 (within pi/8), then three Newton steps. vx sin(g) + vz cos(g) = v sin(g - gamma), so each step
    g := g - sin(g - gamma) takes an error e to e - sin(e) < e^3/6: pi/8 becomes 1e-2, 2e-7, 8e-22, below
    the rounding of sin and cos after the third step (tested: within 4.5e-16 of atan2)."""
    b, g0, g1, g2, out = names
    lines = [f"{b} {op} if abs(vz) <= {TAN_PI_8}*abs(vx) then 0 elseif abs(vx) <= {TAN_PI_8}*abs(vz) "
             "then 1.5707963267948966 else 0.7853981633974483;",
             f"{g0} {op} if vx >= 0 then (if vz >= 0 then -{b} else {b}) else "
             f"(if vz >= 0 then {b} - 3.141592653589793 else 3.141592653589793 - {b});",
             f"{g1} {op} {g0} - (vx*sin({g0}) + vz*cos({g0}))/v;",
             f"{g2} {op} {g1} - (vx*sin({g1}) + vz*cos({g1}))/v;",
             f"{out} {op} {g2} - (vx*sin({g2}) + vz*cos({g2}))/v;"]
    return "\n".join(indent + ln for ln in lines)


def _glide_angle_function() -> str:
    return "\n".join([
        '  function glideAngle "glide angle gamma = -atan2(vz, vx) (rad, in (-pi, pi], positive descending), '
        'without atan: the nearest multiple of pi/4, then three Newton steps on sin and cos"',
        '    input Real vx(unit = "m/s") "horizontal velocity";',
        '    input Real vz(unit = "m/s") "vertical velocity, z up";',
        '    output Real gamma(unit = "rad", displayUnit = "deg") "glide angle (0 at rest)";',
        "  protected",
        '    Real v(unit = "m/s") "speed";',
        '    Real b(unit = "rad") "the multiple of pi/4 nearest to the direction, in the first quadrant";',
        '    Real g0(unit = "rad") "the first guess, within pi/8";',
        '    Real g1(unit = "rad") "after one Newton step";',
        '    Real g2(unit = "rad") "after two";',
        '    Real g3(unit = "rad") "after three";',
        "  algorithm",
        "    v := sqrt(vx*vx + vz*vz);",
        newton_angle(":=", "    ", ("b", "g0", "g1", "g2", "g3")),
        "    gamma := if v > 0 then g3 else 0;",
        "  end glideAngle;"])


def _glider(spec: dict, bounded: bool) -> str:
    d = spec["defaults"]
    co = spec["coefficients"]
    sized = spec["physical"] is not None
    hint = "" if sized else " (this species has no physical sizes in glide's data: set mass, area and chord)"
    if bounded:
        limits = (f'    constant Real alphaMin(unit = "rad", displayUnit = "deg") = {real(co["alpha_min"])} '
                  f'"lower end of the data range ({_deg(co["alpha_min"])} deg)";\n'
                  f'    constant Real alphaMax(unit = "rad", displayUnit = "deg") = {real(co["alpha_max"])} '
                  f'"upper end of the data range ({_deg(co["alpha_max"])} deg)";\n')
        in_range = "alpha >= alphaMin and alpha <= alphaMax"
    else:
        limits, in_range = "", "true"
    area_text = '"projected area S (default: gives the species\' epsilon at the default rho)"'
    rescaled_text = ('"the paper\'s rescaled units (eq 2.5-2.6): SI units do not apply; mass, area, chord, rho, g '
                     'unused"')
    return f'''  model Glider "the glider: pitch in, the state and the forces out (eq 2.3-2.6 of the paper)"
    parameter Real mass(unit = "kg") = {real(d["mass"])} "mass m{hint}";
    parameter Real area(unit = "m2") = {real(d["area"])} {area_text};
    parameter Real chord(unit = "m") = {real(d["chord"])} "characteristic chord length c";
    parameter Real rho(unit = "kg/m3") = {real(d["rho"])} "air density";
    parameter Real g(unit = "m/s2") = {real(d["g"])} "gravitational acceleration";
    parameter Real x0(unit = "m") = {real(d["x0"])} "initial horizontal position";
    parameter Real z0(unit = "m") = {real(d["z0"])} "initial height (no ground in this model: z goes on below 0)";
    parameter Real vx0(unit = "m/s") = {real(d["vx0"])} "initial horizontal velocity";
    parameter Real vz0(unit = "m/s") = {real(d["vz0"])} "initial vertical velocity (negative: descending)";
    parameter Boolean rescaled = {"true" if d["rescaled"] else "false"} {rescaled_text};
{limits}    input Real pitch(unit = "rad", displayUnit = "deg") "pitch angle theta of the chord line, positive nose up";
    output Real x(unit = "m", start = x0, fixed = true) "horizontal position";
    output Real z(unit = "m", start = z0, fixed = true) "height, z up";
    output Real vx(unit = "m/s", start = vx0, fixed = true) "horizontal velocity";
    output Real vz(unit = "m/s", start = vz0, fixed = true) "vertical velocity";
    output Real v(unit = "m/s") "airspeed";
    output Real gamma(unit = "rad", displayUnit = "deg") "glide angle -atan2(vz, vx), positive descending";
    output Real alpha(unit = "rad", displayUnit = "deg") "angle of attack gamma + pitch";
    output Real cl(unit = "1") "lift coefficient CL(alpha) (held at the ends of the data range)";
    output Real cd(unit = "1") "drag coefficient CD(alpha) (held at the ends of the data range)";
    output Real ax(unit = "m/s2") "horizontal acceleration";
    output Real az(unit = "m/s2") "vertical acceleration";
    output Real lift(unit = "N") "lift force (rescaled: in units of the weight)";
    output Real drag(unit = "N") "drag force (rescaled: in units of the weight)";
    output Boolean in_range "the angle of attack lies inside the data range of the coefficients";
  protected
    Coefficients.Lift liftTable "CL(alpha)";
    Coefficients.Drag dragTable "CD(alpha)";
    Real k(unit = "1/m") "rho S / (2 m) = epsilon / c (rescaled: 1)";
    Real b(unit = "rad") "glide angle: the multiple of pi/4 nearest to the direction, in the first quadrant";
    Real g0(unit = "rad") "glide angle: first guess, within pi/8";
    Real g1(unit = "rad") "glide angle after one Newton step";
    Real g2(unit = "rad") "glide angle after two Newton steps";
  equation
    k = if rescaled then 1 else rho*chord*area/(2*mass)/chord;
    v = sqrt(vx*vx + vz*vz);
    // gamma = -atan2(vz, vx) to rounding: vx sin(g) + vz cos(g) = v sin(g - gamma), and three Newton
    // steps from the nearest multiple of pi/4 take the error from pi/8 to below 1e-21 (see glideAngle)
{newton_angle("=", "    ")}
    alpha = gamma + pitch;
    liftTable.alpha = alpha;
    dragTable.alpha = alpha;
    cl = liftTable.c;
    cd = dragTable.c;
    ax = if rescaled then -v*(cl*vz + cd*vx) else k*(vx*vx + vz*vz)*(cl*sin(gamma) - cd*cos(gamma));
    az = if rescaled then v*(cl*vx - cd*vz) - 1 else k*(vx*vx + vz*vz)*(cl*cos(gamma) + cd*sin(gamma)) - g;
    der(x) = vx;
    der(z) = vz;
    der(vx) = ax;
    der(vz) = az;
    lift = if rescaled then k*v*v*cl else mass*(k*v*v)*cl;
    drag = if rescaled then k*v*v*cd else mass*(k*v*v)*cd;
    in_range = {in_range};
    annotation(Documentation(info = {modelica_string(_glider_info(spec, bounded))}));
  end Glider;'''


def _glider_info(spec: dict, bounded: bool) -> str:
    lo, hi = (spec["alpha_range_deg"] or [None, None])
    rng = (f"[{lo:.6g}, {hi:.6g}] deg" if bounded else "unbounded (constant coefficients)")
    return f"""<html>
<p>The non-equilibrium glide of {_text(spec['species']['name'])} in the vertical plane, pitch as input
({PAPER}).</p>
<p>State: position (x, z), z up, and velocity (vx, vz). Glide angle gamma = -atan2(vz, vx) (positive
when descending), angle of attack alpha = gamma + pitch; CL(alpha), CD(alpha) from
<code>Coefficients</code>, held at the nearest end of the data range {rng} outside it
(<code>in_range</code> says which).</p>
<p>SI units (eq 2.3-2.4), with k = epsilon / c = rho S / (2 m):</p>
<pre>
  der(vx) = k v^2 (CL sin(gamma) - CD cos(gamma))
  der(vz) = k v^2 (CL cos(gamma) + CD sin(gamma)) - g
  lift = m k v^2 CL,  drag = m k v^2 CD
</pre>
<p>Rescaled units (<code>rescaled = true</code>, eq 2.5-2.6; time in sqrt(2 W_S/(rho g^2)), velocity in
sqrt(2 W_S/rho), lift and drag in units of the weight):</p>
<pre>
  der(vx) = -v (CL vz + CD vx)
  der(vz) =  v (CL vx - CD vz) - 1
</pre>
<p>der(x) = vx, der(z) = vz. The same equations, operation for operation, as glide's FMUs
(glidecore/runtime/core.py, fmu_src/native/glide_core.h). Unlike the FMUs this model has no ground (z0 &gt; 0 does
not end the glide), no <code>strict</code> mode and no <code>landed</code>/<code>landing_time</code>:
add a <code>when</code> clause in a model of your own for those.</p>
</html>"""


def _package_info(spec: dict, bounded: bool, loop: dict | None) -> str:
    sp = spec["species"]
    rec = spec.get("recipe") or {}
    co = spec["coefficients"]
    rows = [("species", f"{_text(sp['name'])} (<i>{_text(sp['latin'])}</i>), glide id "
                        f"<code>{_text(sp['id'])}</code>"),
            ("source of the data", _text(sp["citation"])),
            ("data kind", _text(sp["kind"]))]
    if sp.get("note"):
        rows.append(("note", _text(sp["note"])))
    if spec.get("files"):
        rows.append(("data files", ", ".join(f"<code>{_text(f)}</code>" for f in spec["files"])))
    if rec:
        fit = [f"{k} = {_text(rec[k])}" for k in ("degree", "smoothing", "range_deg", "resample_deg")
               if rec.get(k) is not None]
        rows.append(("fit", "smoothing spline, " + ", ".join(fit)))
    if spec.get("physical"):
        ph = spec["physical"]
        rows.append(("sizes", f"epsilon = {ph['epsilon']:.6g}, chord = {ph['chord_m']:.6g} m"
                              + (f", mass = {ph['mass_kg']:.6g} kg" if ph.get("mass_kg") else "")
                              + f" ({_text(ph.get('source', ''))})"))
    else:
        rows.append(("sizes", "none in glide's data: the glider runs in the paper's rescaled units "
                              "(rescaled = true) unless mass, area and chord are set"))
    rows.append(("tables", f"lift {len(co['lift']['coeffs'])} pieces of degree {len(co['lift']['coeffs'][0]) - 1}, "
                           f"drag {len(co['drag']['coeffs'])} pieces of degree {len(co['drag']['coeffs'][0]) - 1}; "
                           "alpha range " + (f"[{spec['alpha_range_deg'][0]:.6g}, {spec['alpha_range_deg'][1]:.6g}] deg"
                                             if bounded else "unbounded")))
    table = "\n".join(f"<tr><th align=\"left\">{k}</th><td>{v}</td></tr>" for k, v in rows)
    if loop:
        ex = (f"<li><code>Examples.ClosedLoop</code>: a PI pitch controller, pitch = trim + kp e + ki integral(e), "
              f"e = gamma - gamma_ref, holding the {_text(loop['type'])} at glide angle {_deg(loop['gamma_ref'])} deg "
              f"and pitch {_deg(loop['pitch_trim'])} deg ({_text(loop['units'])} units), gains from glide's design "
              f"(python-control: glidecore.fmu.controller.design_pi, {_text(loop['origin'])}).</li>")
    else:
        ex = ("<li>no closed-loop example: the pitch cannot hold an equilibrium of this species (constant "
              "coefficients do not depend on the angle of attack), or glide's controller design found no "
              "stabilising gains.</li>")
    return f"""<html>
<p>glide {__version__}: the glide dynamics of one animal glider from its lift and drag curves, after
{PAPER}. Generated by <code>glide modelica</code>; do not edit (regenerate instead).</p>
<table>
{table}
</table>
<p><code>Coefficients.CL</code> and <code>Coefficients.CD</code> are the smoothing splines of the data as
exact piecewise polynomials, the breakpoints and coefficients the native FMU carries (its
<code>sources/glide_model.h</code>): on piece i, breaks[i] &lt;= alpha &lt; breaks[i+1], the polynomial
sum_j c_ij (alpha - breaks[i])^(k-j) by Horner's rule; the piece is found by a binary tree of
comparisons. <code>dCL</code>, <code>dCD</code>, <code>d2CL</code>, <code>d2CD</code> are the tables'
derivatives with respect to alpha (per rad), used by the paper's stability analysis
(tau = CL'/CD + 3, Delta = (CL/CD)' + (CL/CD)^2 + 1, eq 2.10).</p>
<ul>
<li><code>Glider</code>: the model, pitch as input.</li>
<li><code>Examples.Glide</code>: a glide at constant pitch from the species' default launch.</li>
{ex}
</ul>
<p>Plain Modelica 3 without the Modelica Standard Library; checked by glide's tests with pymoca + CasADi and
with the <code>modelica</code> package against the native FMU in fmpy.</p>
</html>"""


def _examples(spec: dict, loop: dict | None) -> str:
    stop = spec["default_experiment"]["stop_time"]
    out = ['  package Examples "a glide at constant pitch; the PI pitch controller holding an equilibrium"',
           '    model Glide "a glide at constant pitch from the species\' default launch"',
           '      parameter Real pitch(unit = "rad", displayUnit = "deg") = 0 "constant pitch";',
           '      Glider glider "the glider";',
           "    equation",
           "      glider.pitch = pitch;",
           f"      annotation(experiment(StartTime = 0, StopTime = {real(stop)}, Tolerance = 1e-10));",
           "    end Glide;"]
    if loop:
        out += [
            "",
            f'    model ClosedLoop "PI pitch control holding the {loop["type"]} at glide angle '
            f'{_deg(loop["gamma_ref"])} deg (pitch {_deg(loop["pitch_trim"])} deg)"',
            f'      parameter Real kp(unit = "1") = {real(loop["kp"])} "proportional gain (rad of pitch per rad of '
            f'glide-angle error)";',
            f'      parameter Real ki(unit = "1/s") = {real(loop["ki"])} "integral gain (per time unit)";',
            f'      parameter Real gamma_ref(unit = "rad", displayUnit = "deg") = {real(loop["gamma_ref"])} '
            '"glide angle to hold";',
            f'      parameter Real pitch_trim(unit = "rad", displayUnit = "deg") = {real(loop["pitch_trim"])} '
            '"pitch at the equilibrium (feed-forward)";',
            f'      parameter Real pitch_min(unit = "rad", displayUnit = "deg") = {real(loop["pitch_min"])} '
            '"lower pitch limit";',
            f'      parameter Real pitch_max(unit = "rad", displayUnit = "deg") = {real(loop["pitch_max"])} '
            '"upper pitch limit";',
            f'      Glider glider(rescaled = {"true" if loop["units"] == "rescaled" else "false"}, '
            f'vx0 = {real(loop["vx0"])}, vz0 = {real(loop["vz0"])}) "the glider, launched near the equilibrium";',
            '      Real e(unit = "rad") "glide-angle error gamma - gamma_ref";',
            '      Real integral(unit = "rad.s", start = 0, fixed = true) "integral of the error";',
            '      Real u(unit = "rad") "pitch command before the limits";',
            "    equation",
            "      e = glider.gamma - gamma_ref;",
            "      der(integral) = if u > pitch_max and ki*e > 0 or u < pitch_min and ki*e < 0 then 0 else e "
            '"conditional integration: no wind-up beyond a pitch limit";',
            "      u = pitch_trim + kp*e + ki*integral;",
            "      glider.pitch = if u < pitch_min then pitch_min elseif u > pitch_max then pitch_max else u;",
            f"      annotation(experiment(StartTime = 0, StopTime = {real(loop['stop_time'])}, Tolerance = 1e-10),",
            f"        Documentation(info = {modelica_string(_loop_info(loop))}));",
            "    end ClosedLoop;"]
    out.append("  end Examples;")
    return "\n".join(out)


def _loop_info(loop: dict) -> str:
    poles = ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in loop["closed_loop_poles"])
    opoles = ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in loop["open_loop_poles"])
    return f"""<html>
<p>A continuous-time PI pitch controller, the law of glide's closed-loop scenario: pitch = pitch_trim +
kp e + ki integral(e), e = gamma - gamma_ref, limited to [pitch_min, pitch_max]; the integral stops
while the command is beyond a limit and the error would push it further (conditional integration, as in
glide's controller FMU). The gains come from
<code>glidecore.fmu.controller.design_pi</code> ({_text(loop['origin'])}): python-control linearises the
glide system at the {_text(loop['type'])} (open-loop poles {opoles}) and chooses the gains that make the
closed-loop poles decay fastest with damping ratio at least 0.6 (closed-loop poles {poles}, per time unit
of the {_text(loop['units'])} units). The launch is near the equilibrium, which is unstable at fixed pitch
when it is a saddle.</p>
</html>"""


def package_text(spec: dict, loop: dict | None) -> str:
    """The whole ``package.mo`` of the species described by ``spec`` (:func:`glidecore.fmu.spec.model_spec`)
    with the closed-loop example ``loop`` (:func:`glidecore.modelica.design.closed_loop_design`, or
    None)."""
    sp = spec["species"]
    name = package_name(sp["id"])
    co = spec["coefficients"]
    bounded = co["alpha_min"] is not None and co["alpha_max"] is not None
    head = [f"// generated by glide {__version__} (glide modelica): Modelica library of one species",
            f"{ID_LINE}{sp['id']}",  # a checked identifier: letters, digits, '_' and '-' only
            f"package {name} {modelica_string('glide: ' + sp['name'] + ' (' + sp['citation'] + ')')}"]
    parts = ["\n".join(head), _coefficients(co, bounded), _glide_angle_function(), _glider(spec, bounded),
             _examples(spec, loop),
             f"  annotation(Documentation(info = {modelica_string(_package_info(spec, bounded, loop))}));",
             f"end {name};", ""]
    return "\n\n".join(parts)
