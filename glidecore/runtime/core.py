"""The glide FMU's model: parameters, checks, one co-simulation step, model-exchange derivatives and events.

Shared by the FMI 2 and FMI 3 slaves (``fmu_src/slave_fmi2.py``, ``slave_fmi3.py``).
It is part of :mod:`glidecore.runtime`, which the build copies whole into a package inside the
FMU's ``resources/`` whose name is unique per glide version and content (two FMUs in one process
never load each other's code); it imports in glidecore too (``glidecore.runtime.core``). It needs
numpy and nothing else.

Units: SI (s, m, m/s, kg, N, rad), or the paper's rescaled units when the
parameter ``rescaled`` is true (then x, z, vx, vz, time and the accelerations
are rescaled, lift and drag are in units of the weight, and mass, area,
chord, rho and g are not used).

Behaviour (documented in the docs' "Using the FMU", docs/guide/fmu.md):

* each co-simulation step integrates adaptively (Dormand-Prince 5(4),
  rtol 1e-10, atol 1e-12) from the step's start to its end, whatever the
  communication step;
* with ``z0 > 0`` the ground z = 0 ends the glide: the step that reaches it
  stops at the touchdown point (located on the integrator's dense output),
  sets ``landed`` and ``landing_time``; later steps hold that state and ask
  the master to stop;
* outside the data range of the coefficients the FMU logs one warning, sets
  ``in_range`` false and holds CL and CD at the nearest end of the range;
  with ``strict`` true leaving the range is an error instead (the step is
  rejected and the state stays where the step began);
* a communication step size that is not positive or beyond MAX_STEP (1e4 s, or rescaled time units) is
  refused (the step fails, the state is not changed);
* an invalid parameter or pitch (NaN, infinite, beyond +-90 deg, a mass,
  area, chord, rho or g that is not positive) makes the step fail with a
  message naming the variable; the state is not changed.
"""

from __future__ import annotations

import json
import math
import os

from .stepping import Stepper, StepperError
from .system import PITCH_LIMIT, GlideSystem, angle_of_attack, glide_angle, range_margin
from .tables import CoefficientTables

MODEL_FILE = "glide_model.json"
#: parameters in SI units (a Real each), in the order they are registered
PHYSICAL = ("mass", "area", "chord", "rho", "g")
INITIAL = ("x0", "z0", "vx0", "vz0")
STATES = ("x", "z", "vx", "vz")
#: Real outputs besides the states
DERIVED = ("v", "gamma", "alpha", "ax", "az", "lift", "drag", "cl", "cd", "landing_time")
#: the FMUs' tolerances (glidecore.integrate.TOLERANCES['fmu'] says the same; the runtime imports nothing outside)
RTOL, ATOL = 1e-10, 1e-12
#: the largest communication step of one doStep (s, or rescaled time; fmu_src/native/glide_core.h's GLIDE_MAX_STEP):
#: in a steady glide the integrator's steps settle at a size set by rounding, so a step's work grows with h (1e4:
#: about 16,500 integrator steps, under a second here); a larger h (1e300 never returned) is refused
MAX_STEP = 1e4
#: the entries of an FMU state (:meth:`FmuModel.state_dict`): numbers and booleans
STATE_NUMBERS = ("time", "x", "z", "vx", "vz", "pitch", "landing_time", "h") + PHYSICAL + INITIAL
STATE_FLAGS = ("landed", "warned", "rescaled", "strict")


class StepFailed(Exception):
    """A step that cannot be taken; the message says why (names the variable and the value)."""


class _Scales:
    """epsilon, chord (m) and g (m/s^2) for :class:`GlideSystem` in physical units."""

    def __init__(self, epsilon, chord, g):
        self.epsilon, self.chord, self.g = epsilon, chord, g


def load_spec(resources) -> dict:
    """The FMU's model file (coefficient tables, defaults, provenance) from its resources folder."""
    with open(os.path.join(resources, MODEL_FILE), encoding="utf-8") as fh:
        return json.load(fh)


class FmuModel:
    """One FMU instance's model: parameters and input as attributes, the state, and the FMI operations."""

    def __init__(self, spec: dict, log=None):
        self.spec = spec
        self.tables = self.load_tables(spec)
        self.log = log or (lambda level, message: None)
        d = spec["defaults"]
        for name in PHYSICAL + INITIAL:
            setattr(self, name, float(d[name]))
        self.rescaled = bool(d["rescaled"])
        self.strict = bool(d["strict"])
        self.pitch = 0.0
        self.time = 0.0
        self.stepper = Stepper(RTOL, ATOL)
        self._system = None
        self._system_key = None
        self._k1 = None
        self._outputs = None
        self.reset_state()

    def load_tables(self, spec: dict):
        """The coefficient tables of the model file (a Reynolds family's FMU model replaces this)."""
        return CoefficientTables.from_dict(spec["coefficients"])

    # --- state ---------------------------------------------------------------------------------------------
    def reset_state(self):
        """State from the initial-value parameters (also before initialization, for the start values)."""
        self.x, self.z, self.vx, self.vz = self.x0, self.z0, self.vx0, self.vz0
        self.landed = False
        self.landing_time = 0.0
        self.warned = False
        self.stepper.h = 0.0
        self._k1 = None
        self._outputs = None

    def state_dict(self) -> dict:
        """Everything that makes up the instance's state (for get/set/serialise FMU state), JSON-ready."""
        return {"time": self.time, "x": self.x, "z": self.z, "vx": self.vx, "vz": self.vz, "pitch": self.pitch,
                "landed": self.landed, "landing_time": self.landing_time, "warned": self.warned,
                "h": self.stepper.h, "rescaled": self.rescaled, "strict": self.strict,
                **{n: getattr(self, n) for n in PHYSICAL + INITIAL}}

    def state_problem(self, state) -> str | None:
        """Why ``state`` is not a :meth:`state_dict` of this model (None when it is one): the same keys,
        numbers where numbers are and booleans where booleans are."""
        if not isinstance(state, dict):
            return "its model state is not a mapping"
        want = set(STATE_FLAGS + STATE_NUMBERS)
        if set(state) != want:
            return f"its model state does not have the variables of this model ({len(state)} entries)"
        for key in STATE_NUMBERS:
            v = state[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return f"its model state has a {key} that is not a number"
        for key in STATE_FLAGS:
            if not isinstance(state[key], bool):
                return f"its model state has a {key} that is not a boolean"
        return None

    def load_state(self, state: dict):
        """Restore a :meth:`state_dict` (checked by :meth:`state_problem` first)."""
        for key, value in state.items():
            if key == "h":
                self.stepper.h = value
            else:
                setattr(self, key, value)
        self._k1 = None
        self._outputs = None

    def changed(self):
        """Called by every setter: cached derivatives and outputs are out of date."""
        self._k1 = None
        self._outputs = None

    # --- checks --------------------------------------------------------------------------------------------
    def problems(self) -> list[str]:
        """What is wrong with the parameters and the input (empty when a step can be taken)."""
        out = []
        if not self.rescaled:
            for name, unit in zip(PHYSICAL, ("kg", "m2", "m", "kg/m3", "m/s2")):
                value = getattr(self, name)
                if not (math.isfinite(value) and value > 0.0):
                    hint = ("; this species has no physical sizes in glide's data: set mass, area and chord, or "
                            "run with rescaled = true") if self.spec.get("physical") is None else ""
                    out.append(f"parameter {name} = {value:g} {unit} must be finite and positive{hint}")
        for name in INITIAL:
            value = getattr(self, name)
            if not math.isfinite(value):
                out.append(f"parameter {name} = {value:g} must be finite")
        p = self.pitch
        if not math.isfinite(p):
            out.append(f"input pitch = {p:g} rad is not finite")
        elif abs(p) > PITCH_LIMIT:
            out.append(f"input pitch = {p:g} rad ({math.degrees(p):g} deg) is beyond +-90 deg")
        return out

    def valid(self) -> bool:
        """The quick form of :meth:`problems` (every step calls it): True when nothing is wrong."""
        inf = math.inf
        p = self.pitch
        return ((self.rescaled or (0.0 < self.mass < inf and 0.0 < self.area < inf and 0.0 < self.chord < inf
                                   and 0.0 < self.rho < inf and 0.0 < self.g < inf))
                and -inf < self.x0 < inf and -inf < self.z0 < inf and -inf < self.vx0 < inf and -inf < self.vz0 < inf
                and -PITCH_LIMIT <= p <= PITCH_LIMIT)

    def check(self):
        if not self.valid():
            raise StepFailed("; ".join(self.problems()))

    # --- the glide system ----------------------------------------------------------------------------------
    def system(self) -> GlideSystem:
        """The glide system for the current parameters (rebuilt when a tunable parameter changed)."""
        key = (self.rescaled,) + tuple(getattr(self, n) for n in PHYSICAL)
        if key != self._system_key:
            if self.rescaled:
                self._system = GlideSystem(self.tables)
            else:
                eps = self.rho * self.chord * self.area / (2.0 * self.mass)
                self._system = GlideSystem(self.tables, "physical", _Scales(eps, self.chord, self.g),
                                           mass=self.mass)
            self._system_key = key
            self._k1 = None
        return self._system

    def _rhs(self, pitch):
        acc = self.system().accelerations

        def f(t, y):
            ax, az = acc(y[2], y[3], pitch, "hold")
            return [y[2], y[3], ax, az]

        return f

    def start(self):
        """Enter the glide: state from x0, z0, vx0, vz0 (called when initialization ends)."""
        self.check()
        if self.vx0 == 0.0 and self.vz0 == 0.0:
            raise StepFailed("parameters vx0 = vz0 = 0: a glide needs a launch speed > 0 (the angle of attack "
                             "is undefined at rest)")
        self.reset_state()
        self.system()
        self.note_range()

    def note_range(self):
        """Warn once when the angle of attack is outside the data range; strict: an error instead."""
        if self.in_range():
            return
        lo, hi = (math.degrees(a) for a in self.tables.alpha_range)
        alpha = math.degrees(glide_angle(self.vx, self.vz) + self.pitch)
        msg = (f"angle of attack {alpha:.4g} deg at t = {self.time:.6g} is outside the data range [{lo:.4g}, "
               f"{hi:.4g}] deg of the coefficients")
        if self.strict:
            raise StepFailed(msg + " (strict = true)")
        if not self.warned:
            self.warned = True
            self.log("warning", msg + "; CL and CD are held at the nearest end of the range from here on "
                                      "(in_range = false; set strict = true to stop instead)")

    def in_range(self) -> bool:
        return bool(range_margin(angle_of_attack(self.vx, self.vz, self.pitch), self.tables.alpha_range) >= 0.0)

    # --- co-simulation ---------------------------------------------------------------------------------------
    def do_step(self, t: float, h: float) -> str:
        """Advance from ``t`` by ``h``: 'ok', 'landed' (this step reached the ground) or 'stop' (already landed).

        Raises StepFailed, leaving the state as it was, when the step cannot be taken.
        """
        if self.landed:
            self.time = t + h
            return "stop"
        if not (0.0 < h <= MAX_STEP):  # also NaN and infinities
            raise StepFailed(f"communication step size {h:g} must be positive and at most {MAX_STEP:g} (the FMU's "
                             "bound on one step)")
        self.check()
        self.note_range()  # strict: refuses a step that would begin outside the data range
        pitch = float(self.pitch)
        f = self._rhs(pitch)
        y0 = [self.x, self.z, self.vx, self.vz]
        ground = self.z0 > 0.0
        alpha_range = self.tables.alpha_range

        if self.strict:  # the data range's one rule (system.range_margin), as the C port's glide_range_margin
            def event(tt, y):
                margin = range_margin(angle_of_attack(y[2], y[3], pitch), alpha_range)
                return min(y[1], margin) if ground else margin
        else:
            event = (lambda tt, y: y[1]) if ground else None
        h_saved = self.stepper.h
        try:
            t1, y, hit, k_last = self.stepper.advance(f, t, y0, t + h, event=event, k1=self._k1)
        except StepperError as exc:
            self.stepper.h = h_saved
            raise StepFailed(f"the integrator failed: {exc}") from None
        if hit and self.strict and not (ground and y[1] <= 1e-12 * max(1.0, abs(self.z0))):
            self.stepper.h = h_saved  # reject the step: the state stays where it began
            self._k1 = None
            alpha = math.degrees(glide_angle(y[2], y[3]) + pitch)
            raise StepFailed(f"the angle of attack reaches the edge of the data range ({alpha:.6g} deg) at "
                             f"t = {t1:.9g}, inside this step (strict = true); the step is rejected")
        self.x, self.z, self.vx, self.vz = y
        self.time = t + h
        self._outputs = None
        if hit:
            self.z = 0.0 if abs(self.z) < 1e-9 else self.z
            self.landed = True
            self.landing_time = t1
            self._k1 = None
            return "landed"
        self._k1 = k_last
        self.note_range()
        return "ok"

    # --- model exchange ------------------------------------------------------------------------------------
    def derivatives(self) -> list[float]:
        """(x', z', vx', vz') at the current state and input (zero once landed)."""
        if self.landed:
            return [0.0, 0.0, 0.0, 0.0]
        self.check()
        ax, az = self.system().accelerations(self.vx, self.vz, float(self.pitch), "hold")
        return [self.vx, self.vz, float(ax), float(az)]

    def event_indicators(self) -> list[float]:
        """[z (ground; 1 without a ground), alpha - alpha_min, alpha_max - alpha] (rad; 1 when unbounded)."""
        lo, hi = self.tables.alpha_range
        alpha = glide_angle(self.vx, self.vz) + float(self.pitch)
        ground = self.z if (self.z0 > 0.0 and not self.landed) else 1.0
        return [ground, alpha - lo if math.isfinite(lo) else 1.0, hi - alpha if math.isfinite(hi) else 1.0]

    def update_discrete(self) -> bool:
        """After an event or a step of the master: land, note the data range; True asks the master to stop."""
        self._outputs = None
        if self.z0 > 0.0 and not self.landed and self.z <= 0.0:
            self.landed = True
            self.landing_time = self.time
            return True
        if not self.landed:
            self.note_range()
        return self.landed

    # --- outputs ---------------------------------------------------------------------------------------------
    def outputs(self) -> dict:
        """Every output at the current state (cached until the state, input or parameters change).

        With an invalid parameter or pitch, the outputs that depend on them (alpha, ax, az, lift, drag, cl,
        cd) are NaN and in_range is false: they never silently keep old values.
        """
        if self._outputs is None:
            if not self.valid():
                nan = float("nan")
                o = {k: nan for k in DERIVED}
                o["v"], o["gamma"] = math.hypot(self.vx, self.vz), glide_angle(self.vx, self.vz)
                o["in_range"] = False
            else:
                y = [self.x, self.z, self.vx, self.vz]
                o = {k: float(v) if k != "in_range" else bool(v)
                     for k, v in self.system().outputs(y, float(self.pitch), "hold").items()}
                if self.landed:
                    o["ax"] = o["az"] = 0.0
            o["landed"] = self.landed
            o["landing_time"] = self.landing_time
            self._outputs = o
        return self._outputs
