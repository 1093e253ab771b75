"""The glide model when the curves depend on the Reynolds number: two-dimensional tables, the system, the FMU's model.

A family's curves (:class:`glidecore.aero.reynolds.ReynoldsFamily`) are

    CL(alpha, Re) = sum_i w_i(ln Re) CL_i(alpha),        CD likewise,

with CL_i, CD_i the members' fitted splines and w_i the natural cubic spline's cardinal functions over the
knots ln Re_i (two members: linear). Both factors are piecewise polynomials, so the family is held exactly by
:class:`ReynoldsTables`: one :class:`~glidecore.runtime.tables.CoefficientTables` per member (in alpha) and one
:class:`~glidecore.runtime.tables.Piecewise` per weight (in ln Re), a tensor-product table in (alpha, ln Re).
:func:`glidecore.aero.reynolds_tables.family_tables` makes it from a family; the family FMU carries it as JSON
and checks it as untrusted input on loading (:meth:`ReynoldsTables.from_dict`: finite, sizes bounded, and the
SHA-256 of its canonical JSON, :func:`tables_digest`).

The equations are the paper's (eq 2.5-2.6 rescaled, eq 2.3-2.4 physical) with CL and CD taken at the speed's
Reynolds number Re = r |v|: r = Re* = rho c V* / mu in rescaled units (V* = sqrt(c g / epsilon)), r = rho c / mu
in SI units (:class:`ReynoldsGlideSystem`). Outside the family's Reynolds range the coefficients are held at
the nearest member's end (``outside`` 'hold' or 'extend' for Re; an integrator's stop event ends the glide on
the edge, :meth:`ReynoldsGlideSystem.reynolds_margin`); 'raise' refuses. Like the rest of
:mod:`glidecore.runtime` this module needs numpy and the standard library only: the FMU carries a copy.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from .core import FmuModel, StepFailed, _Scales
from .errors import OutOfRangeError, ParameterError
from .slave_common import _canonical
from .system import GlideSystem, angle_of_attack, cartesian_rhs, glide_angle, physical_rhs, range_margin
from .tables import CoefficientTables, Piecewise

#: bounds on a family's tables read from a file (an FMU's resources are untrusted input)
MAX_MEMBERS = 64
MAX_PIECES = 20_000
MAX_DEGREE = 7
#: a Reynolds number within this much of ln Re of an edge counts as inside
LOG_RE_TOL = 1e-12


def tables_digest(d: dict) -> str:
    """SHA-256 (hex) of the canonical JSON of a :meth:`ReynoldsTables.as_dict` (sorted keys, no spaces)."""
    return hashlib.sha256(_canonical(d)).hexdigest()


def _check_piecewise(what: str, d) -> Piecewise:
    if not isinstance(d, dict) or set(d) != {"breaks", "coeffs"}:
        raise ParameterError(f"{what}: a piecewise polynomial is {{breaks, coeffs}}")
    b, c = d["breaks"], d["coeffs"]
    if not isinstance(b, list) or not isinstance(c, list) or not 2 <= len(b) <= MAX_PIECES + 1:
        raise ParameterError(f"{what}: between 2 and {MAX_PIECES + 1} breakpoints needed")
    if not all(isinstance(r, list) and 1 <= len(r) <= MAX_DEGREE + 1 for r in c):
        raise ParameterError(f"{what}: each piece needs 1 to {MAX_DEGREE + 1} coefficients")
    for x in b + [v for r in c for v in r]:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ParameterError(f"{what}: breakpoints and coefficients must be numbers")
    return Piecewise(b, c)  # checks finite, increasing, shapes


class ReynoldsTables:
    """CL(alpha, Re), CD(alpha, Re) as exact piecewise polynomials in alpha (per member) and ln Re (weights).

    Parameters
    ----------
    members : list of CoefficientTables
        The members' curves, in the order of ``log_re``.
    log_re : list of float
        ln Re_i of the members, increasing.
    weights : list of Piecewise
        w_i(ln Re) on the breakpoints ``log_re``.
    name : str

    Attributes
    ----------
    alpha_min, alpha_max : float
        The angles (rad) every member covers.
    reynolds_range : (float, float)
        (Re_1, Re_n).
    """

    def __init__(self, members, log_re, weights, name: str = ""):
        if not 2 <= len(members) <= MAX_MEMBERS or len(log_re) != len(members) or len(weights) != len(members):
            raise ParameterError(f"a Reynolds family's tables need 2 to {MAX_MEMBERS} members, as many ln Re and "
                                 f"weights; got {len(members)}, {len(log_re)} and {len(weights)}")
        x = [float(v) for v in log_re]
        if not all(math.isfinite(v) for v in x) or any(not x[i] < x[i + 1] for i in range(len(x) - 1)):
            raise ParameterError("the members' ln Re must be finite and increasing")
        for w in weights:
            if len(w.breaks) != len(x) or any(abs(a - b) > 1e-9 * max(1.0, abs(b)) for a, b in zip(w.breaks, x)):
                raise ParameterError("each weight's breakpoints must be the members' ln Re")
        self.members, self.log_re, self.weights, self.name = list(members), x, list(weights), name
        self.alpha_min = max(m.alpha_min for m in members)
        self.alpha_max = min(m.alpha_max for m in members)
        if not self.alpha_min < self.alpha_max:
            raise ParameterError("the members of a Reynolds family share no range of angles of attack")
        self.reynolds_range = (math.exp(x[0]), math.exp(x[-1]))

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The angles of attack (rad) every member covers."""
        return (self.alpha_min, self.alpha_max)

    def log_re_margin(self, reynolds):
        """min(ln Re - ln Re_1, ln Re_n - ln Re): >= 0 inside the family's Reynolds range."""
        lo, hi = self.log_re[0], self.log_re[-1]
        if type(reynolds) is float:
            x = math.log(reynolds) if reynolds > 0.0 else -math.inf
            return min(x - lo, hi - x)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.log(np.asarray(reynolds, dtype=float))
        return np.minimum(x - lo, hi - x)

    def _log_re(self, reynolds, outside: str):
        lo, hi = self.log_re[0], self.log_re[-1]
        if type(reynolds) is float:
            x = math.log(reynolds) if reynolds > 0.0 else -math.inf
            if outside == "raise" and not (lo - LOG_RE_TOL <= x <= hi + LOG_RE_TOL):
                self._refuse(reynolds)
            return lo if x < lo else (hi if x > hi else x)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.log(np.asarray(reynolds, dtype=float))
        if outside == "raise" and not np.all((x >= lo - LOG_RE_TOL) & (x <= hi + LOG_RE_TOL)):
            bad = np.asarray(reynolds, dtype=float)[~((x >= lo - LOG_RE_TOL) & (x <= hi + LOG_RE_TOL))]
            self._refuse(float(bad.flat[0]))
        return np.clip(x, lo, hi)

    def _refuse(self, reynolds):
        lo, hi = self.reynolds_range
        raise OutOfRangeError(f"Reynolds number {reynolds:.6g} is outside the family {self.name} "
                              f"[{lo:.6g}, {hi:.6g}]")

    def clcd_re(self, alpha, reynolds, outside: str = "raise"):
        """(CL, CD) at angles ``alpha`` (rad) and Reynolds numbers ``reynolds``.

        ``outside`` applies to the angle as in :class:`CoefficientTables` ('raise', 'nan', 'extend', 'hold');
        for the Reynolds number 'raise' refuses one outside the family's range, any other mode holds it at the
        nearest end (the weights are not extrapolated).
        """
        x = self._log_re(reynolds, outside)
        if type(alpha) is float and type(x) is float and outside in ("hold", "extend"):
            cl = cd = 0.0
            for m, w in zip(self.members, self.weights):
                wi = w.value(x)
                a, b = m.clcd_float(alpha, outside)
                cl += wi * a
                cd += wi * b
            return cl, cd
        cl = cd = 0.0
        for m, w in zip(self.members, self.weights):
            wi = w(x)
            a, b = m.clcd(alpha, outside=outside)
            cl = cl + wi * np.asarray(a)
            cd = cd + wi * np.asarray(b)
        if np.ndim(cl) == 0:
            return float(cl), float(cd)
        return cl, cd

    def as_dict(self) -> dict:
        """JSON-ready: the members' tables, ln Re and the weights."""
        return {"name": self.name, "log_re": self.log_re, "members": [m.as_dict() for m in self.members],
                "weights": [w.as_dict() for w in self.weights]}

    @classmethod
    def from_dict(cls, d, digest: str | None = None) -> "ReynoldsTables":
        """The tables back from :meth:`as_dict`, checked as untrusted input: the layout, numbers that are finite,
        at most :data:`MAX_MEMBERS` members, :data:`MAX_PIECES` pieces of degree at most :data:`MAX_DEGREE`,
        and (``digest`` given) the SHA-256 of its canonical JSON. ParameterError names what is wrong."""
        if not isinstance(d, dict) or set(d) != {"name", "log_re", "members", "weights"}:
            raise ParameterError("a Reynolds family's tables are {name, log_re, members, weights}")
        if digest is not None and tables_digest(d) != digest:
            raise ParameterError("the Reynolds family's tables do not match their SHA-256: the file was changed")
        members, weights = d["members"], d["weights"]
        if not (isinstance(members, list) and isinstance(weights, list) and isinstance(d["log_re"], list)
                and 2 <= len(members) <= MAX_MEMBERS):
            raise ParameterError(f"a Reynolds family's tables need 2 to {MAX_MEMBERS} members")
        for x in d["log_re"]:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise ParameterError("the members' ln Re must be numbers")
        tables = []
        for i, m in enumerate(members):
            if not isinstance(m, dict) or set(m) != {"lift", "drag", "alpha_min", "alpha_max", "name", "source"}:
                raise ParameterError(f"member {i}: coefficient tables are {{lift, drag, alpha_min, alpha_max, name, "
                                     "source}")
            lo, hi = m["alpha_min"], m["alpha_max"]
            for v in (lo, hi):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ParameterError(f"member {i}: the angle range must be finite numbers")
            tables.append(CoefficientTables(_check_piecewise(f"member {i} lift", m["lift"]),
                                            _check_piecewise(f"member {i} drag", m["drag"]), lo, hi,
                                            str(m["name"])[:200], str(m["source"])[:400]))
        ws = [_check_piecewise(f"weight {i}", w) for i, w in enumerate(weights)]
        return cls(tables, d["log_re"], ws, str(d["name"])[:200])


class _AtReynolds:
    """The family's curves at fixed Reynolds numbers, in the interface the equations of motion call."""

    __slots__ = ("tables", "reynolds")

    def __init__(self, tables, reynolds):
        self.tables, self.reynolds = tables, reynolds

    def clcd(self, alpha, outside: str = "raise"):
        return self.tables.clcd_re(alpha, self.reynolds, outside)


class ReynoldsGlideSystem(GlideSystem):
    """The glide system (:class:`~glidecore.runtime.system.GlideSystem`) with CL, CD at Re = r |v|.

    Parameters
    ----------
    coefficients
        Anything with ``alpha_range``, ``reynolds_range``, ``log_re_margin(Re)`` and ``clcd_re(alpha, Re,
        outside)``: :class:`ReynoldsTables`, or the library's family through
        :class:`glidecore.analysis.reynolds_glide.FamilyCoefficients`.
    re_per_speed : float
        r: Re* (rescaled units) or rho c / mu in s/m (physical units).
    units, scales, mass, pitch
        As :class:`GlideSystem`.
    """

    def __init__(self, coefficients, re_per_speed: float, units: str = "rescaled", scales=None,
                 mass: float | None = None, pitch=0.0):
        r = float(re_per_speed)
        if not (math.isfinite(r) and r > 0.0):
            raise ParameterError(f"the Reynolds number per unit speed must be finite and positive, got {r!r}")
        super().__init__(coefficients, units, scales, mass, pitch)
        self.re_per_speed = r

    def reynolds(self, vx, vz):
        """Re = r |v| of the velocity (vx, vz)."""
        if type(vx) is float and type(vz) is float:
            return self.re_per_speed * math.hypot(vx, vz)
        return self.re_per_speed * np.hypot(vx, vz)

    def accelerations(self, vx, vz, pitch, outside: str = "raise"):
        """(vx', vz'): eq 2.5-2.6 (rescaled) or eq 2.3-2.4 (m/s^2) with CL, CD at Re = r |v|."""
        at = _AtReynolds(self.coefficients, self.reynolds(vx, vz))
        if self.units == "rescaled":
            return cartesian_rhs(vx, vz, pitch, at, outside)
        return physical_rhs(vx, vz, pitch, at, self.k, self.g, outside)

    def linearization(self, vx, vz, pitch, outside: str = "raise"):
        raise ParameterError("the Cartesian linearisation of a Reynolds family is not implemented here: use "
                             "glidecore.analysis.reynolds.jacobian (polar form, with the speed partials)")

    def reynolds_margin(self, vx, vz):
        """min(ln Re - ln Re_1, ln Re_n - ln Re): >= 0 while the speed flies inside the family's range."""
        return self.coefficients.log_re_margin(self.reynolds(vx, vz))

    def in_range(self, vx, vz, pitch):
        """True where both the angle of attack and the Reynolds number lie inside the family's data."""
        return (self.range_margin(vx, vz, pitch) >= 0.0) & (self.reynolds_margin(vx, vz) >= -LOG_RE_TOL)

    def outputs(self, state, pitch, outside: str = "raise") -> dict:
        """:meth:`GlideSystem.outputs` at Re = r |v|, with ``reynolds`` (Re of the speed) added; ``in_range``
        holds for the angle of attack and the Reynolds number."""
        y = np.asarray(state, dtype=float)
        vx, vz = y[-2], y[-1]
        if y.ndim == 1:
            vx, vz = float(vx), float(vz)
        gam = glide_angle(vx, vz)
        alpha = gam + pitch
        re_ = self.reynolds(vx, vz)
        cl, cd = self.coefficients.clcd_re(alpha, re_, outside)
        v = np.hypot(vx, vz)
        ax, az = self.accelerations(vx, vz, pitch, outside)
        q = self.k * v * v
        if self.units == "physical" and self.mass is not None:
            lift, drag = self.mass * q * cl, self.mass * q * cd
        else:
            lift, drag = q * cl / self.g, q * cd / self.g
        return {"gamma": gam, "alpha": alpha, "v": v, "ax": ax, "az": az, "cl": cl, "cd": cd, "lift": lift,
                "drag": drag, "reynolds": re_, "in_range": self.in_range(vx, vz, pitch)}


#: the size entries of a family FMU's model file (SI: kg, m^2, m, kg/m^3, Pa s, m/s^2)
SIZE_KEYS = ("mass", "area", "chord", "rho", "mu", "g")


def check_size(size) -> dict:
    """A family FMU's size (:data:`SIZE_KEYS`), each finite and positive, or ParameterError naming the entry."""
    if not isinstance(size, dict) or set(size) != set(SIZE_KEYS):
        raise ParameterError(f"a family FMU's size has the entries {', '.join(SIZE_KEYS)}")
    out = {}
    for k in SIZE_KEYS:
        v = size[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0.0):
            raise ParameterError(f"the size's {k} = {v!r} must be a finite positive number")
        out[k] = float(v)
    return out


class ReynoldsFmuModel(FmuModel):
    """The FMU's model (:class:`~glidecore.runtime.core.FmuModel`) of a Reynolds family.

    The model file holds ``family`` (:meth:`ReynoldsTables.as_dict`), ``family_sha256`` (its digest) and
    ``size`` (:func:`check_size`; mu, the air's viscosity, is fixed there). Re* = rho c V* / mu follows from
    the parameters mass, area, chord, rho and g, also in rescaled units. Outside the family's Reynolds range
    the coefficients are held at the nearest end, ``in_range`` is false and one warning is logged (strict:
    a step that begins there is refused).
    """

    def load_tables(self, spec: dict):
        self.size = check_size(spec["size"])
        self.mu = self.size["mu"]
        return ReynoldsTables.from_dict(spec["family"], digest=spec["family_sha256"])

    def re_per_speed(self) -> float:
        """Re* (rescaled) or rho c / mu (physical) for the current parameters."""
        if self.rescaled:
            eps = self.rho * self.chord * self.area / (2.0 * self.mass)
            return self.rho * self.chord * math.sqrt(self.chord * self.g / eps) / self.mu
        return self.rho * self.chord / self.mu

    def problems(self) -> list[str]:
        out = super().problems()
        if self.rescaled:  # the size fixes Re* in rescaled units too
            for name, unit in zip(("mass", "area", "chord", "rho", "g"), ("kg", "m2", "m", "kg/m3", "m/s2")):
                value = getattr(self, name)
                if not (math.isfinite(value) and value > 0.0):
                    out.append(f"parameter {name} = {value:g} {unit} must be finite and positive (it sets the "
                               "Reynolds number of the speed, also in rescaled units)")
        return out

    def valid(self) -> bool:
        inf = math.inf
        return super().valid() and (0.0 < self.mass < inf and 0.0 < self.area < inf and 0.0 < self.chord < inf
                                    and 0.0 < self.rho < inf and 0.0 < self.g < inf)

    def system(self) -> ReynoldsGlideSystem:
        key = (self.rescaled,) + tuple(getattr(self, n) for n in ("mass", "area", "chord", "rho", "g"))
        if key != self._system_key:
            r = self.re_per_speed()
            if self.rescaled:
                self._system = ReynoldsGlideSystem(self.tables, r)
            else:
                eps = self.rho * self.chord * self.area / (2.0 * self.mass)
                self._system = ReynoldsGlideSystem(self.tables, r, "physical", _Scales(eps, self.chord, self.g),
                                                   mass=self.mass)
            self._system_key = key
            self._k1 = None
        return self._system

    def in_range(self) -> bool:
        if not self.valid():
            return bool(range_margin(angle_of_attack(self.vx, self.vz, self.pitch), self.tables.alpha_range) >= 0.0)
        return bool(self.system().in_range(self.vx, self.vz, self.pitch))

    def outputs(self) -> dict:
        if self._outputs is None and not self.valid():
            o = dict(super().outputs())
            o["reynolds"] = float("nan")
            self._outputs = o
        return super().outputs()

    def note_range(self):
        if self.in_range():
            return
        lo, hi = (math.degrees(a) for a in self.tables.alpha_range)
        r0, r1 = self.tables.reynolds_range
        alpha = math.degrees(glide_angle(self.vx, self.vz) + self.pitch)
        re_ = self.system().reynolds(self.vx, self.vz) if self.valid() else float("nan")
        msg = (f"angle of attack {alpha:.4g} deg, Reynolds number {re_:.4g} at t = {self.time:.6g}: outside the "
               f"family's data (alpha [{lo:.4g}, {hi:.4g}] deg, Re [{r0:.4g}, {r1:.4g}])")
        if self.strict:
            raise StepFailed(msg + " (strict = true)")
        if not self.warned:
            self.warned = True
            self.log("warning", msg + "; CL and CD are held at the nearest end from here on (in_range = false; "
                                      "set strict = true to stop instead)")
