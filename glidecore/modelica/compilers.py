"""Two pure-Python Modelica compilers driven on a glide Modelica package (tests and the docs use these).

* **pymoca + CasADi** (:func:`simulate_pymoca`, in this Python): ``pymoca.backends.casadi.api.transfer_model``
  flattens the model into CasADi expressions (states, their derivatives, algebraic variables, parameters,
  residual equations ``lhs - rhs``); here every equation of the form ``unknown - expression`` is solved for
  its unknown, in dependency order, which gives the explicit ODE der(x) = f(x, t) and every algebraic
  variable as an expression of the states; parameters and start values are evaluated from their bindings;
  CasADi's ``cvodes`` integrator (Adams, tight tolerances) integrates it.
* **the** ``modelica`` **package** (:func:`simulate_modelica`): it needs Python >= 3.12, so it runs in a
  virtual environment of its own (:func:`modelica_python` makes one from a Python 3.12 or later found on
  this machine) through :mod:`glidecore.modelica.modelica_runner`: ``modelica.lang.parse``,
  ``modelica.sim.flatten``, ``causalize`` and ``simulate`` (SciPy's ``solve_ivp``, DOP853, with the model's
  relations as events); the outputs come back as JSON.

Both return ``{"time": array, name: array, ...}`` at the requested output times.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..io.jsonfile import dumps

#: the ``modelica`` package version glide is checked with (pre-alpha: pin it)
MODELICA_REQUIREMENT = "modelica[sim]==0.0.205"
#: the oldest Python the ``modelica`` package runs on
MODELICA_PYTHON = (3, 12)


# --- pymoca + CasADi ------------------------------------------------------------------------------------

def _evaluate(expr, names, values):
    """A CasADi expression with ``names`` substituted by ``values`` (MX), repeatedly until nothing changes."""
    import casadi as ca

    for _ in range(100):
        if not isinstance(expr, ca.MX):
            return expr
        deps = {s.name() for s in ca.symvar(expr)}
        if not deps & set(names):
            return expr
        expr = ca.substitute([expr], [names[n] for n in names], [values[n] for n in names])[0]
    raise OutputError("pymoca: parameter bindings do not resolve (a cycle?)")


def _mx(value):
    """A parameter's value or binding as MX (numbers and booleans as constants)."""
    import casadi as ca

    return value if isinstance(value, ca.MX) else ca.MX(float(value))


def _number(expr) -> float:
    import casadi as ca

    if isinstance(expr, ca.MX):
        if ca.symvar(expr):
            raise OutputError(f"pymoca: {expr} does not evaluate to a number")
        return float(ca.evalf(expr))
    return float(expr)


def pymoca_model(package_dir, model: str):
    """The pymoca CasADi model of ``model`` (a full name, e.g. ``Glide_snake.Examples.Glide``) from the package
    folder ``package_dir``."""
    from pymoca.backends.casadi.api import transfer_model

    return transfer_model(str(package_dir), model, {"check_balanced": True})


@dataclass
class ExplicitOde:
    """A pymoca model as an explicit ODE: der(x) = f(t, x, u), outputs y = g(t, x, u) (CasADi Functions)."""

    x: object
    x0: np.ndarray
    states: list
    inputs: list
    f: object
    g: object
    outputs: list


def explicit_ode(m, outputs=None, parameters: dict | None = None) -> ExplicitOde:
    """The explicit ODE of a pymoca CasADi model whose equations are all assignments ``unknown - expression``
    (each solved for its unknown, in dependency order). ``outputs``: full names (default every state and
    algebraic variable); ``parameters`` overrides parameter values by name. Inputs stay arguments ``u`` of
    f and g. Raises OutputError naming an equation that is not an assignment, or an algebraic loop.
    """
    import casadi as ca

    states = [v.symbol for v in m.states]
    ders = [getattr(v, "symbol", v) for v in m.der_states]
    algs = [v.symbol for v in m.alg_states]
    inputs = [v.symbol for v in m.inputs]
    unknown = {s.name(): s for s in ders + algs}
    # parameters and constants: values (bindings may refer to each other)
    fixed = {v.symbol.name(): v for v in list(m.parameters) + list(m.constants)}
    syms = {n: v.symbol for n, v in fixed.items()}
    given = parameters or {}
    unknown_params = sorted(set(given) - set(fixed))
    if unknown_params:
        raise OutputError(f"pymoca: no parameter named {unknown_params}")
    vals = {n: _mx(given[n] if n in given else v.value) for n, v in fixed.items()}
    num = {n: _number(_evaluate(vals[n], syms, vals)) for n in fixed}
    # equations: unknown - expression (pymoca writes a = b as a - b)
    assign = {}
    for eq in m.equations:
        lhs, rhs = (eq.dep(0), eq.dep(1)) if eq.is_op(ca.OP_SUB) else (None, None)
        if lhs is None or not lhs.is_symbolic() or lhs.name() not in unknown or lhs.name() in assign:
            raise OutputError(f"pymoca: equation {str(eq)[:200]} is not an assignment to an unknown")
        assign[lhs.name()] = rhs
    missing = sorted(set(unknown) - set(assign))
    if missing:
        raise OutputError(f"pymoca: no equation for {missing}")
    order, seen = [], set()

    def visit(name, path=()):
        if name in seen:
            return
        if name in path:
            raise OutputError(f"pymoca: an algebraic loop through {name}")
        for dep in ca.symvar(assign[name]):
            if dep.name() in unknown:
                visit(dep.name(), path + (name,))
        seen.add(name)
        order.append(name)

    for name in assign:
        visit(name)
    solved = {}
    for name in order:  # forward substitution: every unknown as an expression of t, x, u and parameters
        expr = assign[name]
        dep = [d for d in ca.symvar(expr) if d.name() in solved]
        if dep:
            expr = ca.substitute([expr], dep, [solved[d.name()] for d in dep])[0]
        solved[name] = expr
    psyms = [syms[n] for n in fixed]
    pvals = [ca.MX(num[n]) for n in fixed]

    def closed(expr):
        return ca.substitute([ca.MX(expr)], psyms, pvals)[0]

    x, u, t = ca.vertcat(*states), ca.vertcat(*inputs), m.time
    f = ca.Function("f", [t, x, u], [closed(ca.vertcat(*[solved[d.name()] for d in ders]))])
    names = list(outputs) if outputs is not None else [s.name() for s in states] + [a.name() for a in algs]
    by_name = {s.name(): s for s in states + inputs}
    exprs = []
    for n in names:
        if n in solved:
            exprs.append(closed(solved[n]))
        elif n in by_name:
            exprs.append(by_name[n])
        elif n in num:
            exprs.append(ca.MX(num[n]))
        else:
            raise OutputError(f"pymoca: the model has no variable {n!r}")
    g = ca.Function("g", [t, x, u], [ca.vertcat(*exprs)])
    x0 = np.array([_number(_evaluate(_mx(v.start), syms, {n: ca.MX(num[n]) for n in num})) for v in m.states])
    return ExplicitOde(x, x0, [s.name() for s in states], [s.name() for s in inputs], f, g, names)


def simulate_pymoca(package_dir, model: str, times, outputs=None, parameters: dict | None = None,
                    rtol: float = 1e-13, atol: float = 1e-16) -> dict:
    """Simulate ``model`` (no free inputs) of the package in ``package_dir`` with pymoca + CasADi's cvodes
    (Adams, ``rtol``, ``atol``) and return ``{"time": times, name: values}`` for ``outputs`` (full names, e.g.
    ``glider.x``; default all)."""
    import casadi as ca

    m = pymoca_model(package_dir, model)
    ode = explicit_ode(m, outputs, parameters)
    if ode.inputs:
        raise OutputError(f"pymoca: {model} has free inputs {ode.inputs}: simulate a model that sets them")
    grid = np.asarray(times, dtype=float)
    none = ca.DM.zeros(0, 1)
    dae = {"t": m.time, "x": ode.x, "ode": ode.f(m.time, ode.x, none)}
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 10 ** 7, "linear_multistep_method": "adams"}
    F = ca.integrator("F", "cvodes", dae, float(grid[0]), [float(t) for t in grid], opts)  # grid from t0
    xs = np.array(F(x0=ode.x0)["xf"])
    out = np.array([np.array(ode.g(tt, xs[:, k], none)).ravel() for k, tt in enumerate(grid)]).T
    return {"time": grid, **{n: out[i] for i, n in enumerate(ode.outputs)}}


# --- the modelica package (Python >= 3.12) --------------------------------------------------------------

def _python_version(python) -> tuple | None:
    try:
        r = subprocess.run([str(python), "-c", "import sys; print(sys.version_info[0], sys.version_info[1])"],
                           capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return None
    try:
        return tuple(int(p) for p in r.stdout.split()[:2])
    except ValueError:
        return None


def find_python312() -> str | None:
    """A Python >= 3.12 on this machine: ``$GLIDE_PYTHON312`` when set, else the oldest such of ``python3.12``
    ... ``python3.14`` on the PATH (only if it runs: a pyenv shim without that version selected does not)
    and the pyenv installations (``$(pyenv root)/versions/*/bin/python3``), 3.12 first. None when there is
    none."""
    given = os.environ.get("GLIDE_PYTHON312")
    if given:
        return given if (_python_version(given) or (0,)) >= MODELICA_PYTHON else None
    cands = [shutil.which(n) for n in ("python3.12", "python3.13", "python3.14")]
    roots = [os.path.expanduser("~/.pyenv")]
    pyenv = shutil.which("pyenv")
    if pyenv:
        try:
            roots.insert(0, subprocess.run([pyenv, "root"], capture_output=True, text=True, timeout=60).stdout.strip())
        except (OSError, subprocess.TimeoutExpired):
            pass
    for base in filter(None, roots):
        versions = Path(base) / "versions"
        if versions.is_dir():
            cands += [str(d / "bin" / "python3") for d in versions.iterdir()]
    found = []
    for c in dict.fromkeys(filter(None, cands)):
        if Path(c).exists():
            v = _python_version(c)
            if v is not None and v >= MODELICA_PYTHON:
                found.append((v, c))
    return min(found)[1] if found else None


def modelica_python(venv_dir, python: str | None = None) -> str:
    """A Python with the ``modelica`` package: ``$GLIDE_MODELICA_PYTHON`` when set; this Python when it has the
    package (a Python >= 3.12 with glide's extra installed); else the virtual environment ``venv_dir``, made
    from ``python`` or :func:`find_python312` and filled with :data:`MODELICA_REQUIREMENT` by pip when it is
    not there yet. Raises OutputError saying what is missing."""
    given = os.environ.get("GLIDE_MODELICA_PYTHON")
    if given:
        if _has_modelica(given):
            return given
        raise OutputError(f"GLIDE_MODELICA_PYTHON={given} cannot import the modelica package")
    if sys.version_info >= MODELICA_PYTHON and _has_modelica(sys.executable):
        return sys.executable
    venv = Path(venv_dir)
    exe = venv / "bin" / "python"
    if exe.exists() and _has_modelica(exe):
        return str(exe)
    base = python or find_python312()
    if base is None:
        raise OutputError("it needs Python >= 3.12 and none was found (python3.12 on the PATH, pyenv, or "
                          "$GLIDE_PYTHON312)")
    r = subprocess.run([base, "-m", "venv", str(venv)], capture_output=True, text=True)
    if r.returncode != 0:
        raise OutputError(f"cannot make a virtual environment with {base}: {r.stderr.strip()[-300:]}")
    r = subprocess.run([str(exe), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                        MODELICA_REQUIREMENT], capture_output=True, text=True)
    if r.returncode != 0 or not _has_modelica(exe):
        raise OutputError(f"cannot install {MODELICA_REQUIREMENT} into {venv}: {r.stderr.strip()[-300:]}")
    return str(exe)


def _has_modelica(python) -> bool:
    try:
        r = subprocess.run([str(python), "-c", "import modelica.sim, scipy"], capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def simulate_modelica(python, sources, model: str, times, outputs, tolerance: float = 1e-13,
                      absolute: float = 1e-16, method: str = "DOP853", timeout: float = 600) -> dict:
    """Simulate ``model`` with the ``modelica`` package in the Python ``python`` (:func:`modelica_python`):
    ``sources`` are .mo files (the package.mo first), ``outputs`` full variable names; returns
    ``{"time": times, name: values, "events": n, "seconds": time in the runner}``. ``tolerance`` and ``absolute``
    are solve_ivp's rtol and atol."""
    runner = Path(__file__).with_name("modelica_runner.py")
    job = {"sources": [str(s) for s in sources], "model": model, "times": [float(t) for t in times],
           "outputs": list(outputs), "tolerance": tolerance, "absolute": absolute, "method": method}
    r = subprocess.run([str(python), str(runner)], input=dumps(job, indent=None, nonfinite="keep"), capture_output=True, text=True,
                       timeout=timeout)
    if r.returncode != 0:
        raise OutputError(f"the modelica package failed on {model}: {r.stderr.strip()[-2000:]}")
    data = json.loads(r.stdout)
    out = {"time": np.array(data["time"]), "events": data["events"], "seconds": data["seconds"]}
    out.update({n: np.array(v, dtype=float) for n, v in data["values"].items()})
    return out


if __name__ == "__main__":  # pragma: no cover - a manual check
    print(find_python312() or "no Python >= 3.12", file=sys.stderr)
