"""Designing a glider's dynamics: lift and drag curves that put chosen equilibria where they are wanted.

The inverse problem of the paper's closing suggestion (issue 22), in a layer of its own above the analysis,
the FMUs, the scenarios and the reports:

* :mod:`.spec`: design files (TOML, every key checked): base curves, targets, limits, objective, solver;
* :mod:`.curves`: the base plus C4 B-spline corrections (linear in the design vector);
* :mod:`.targets`: targets as smooth constraints with exact gradients (:func:`~.targets.build_problem`), and
  :mod:`.limit_rows` the limits; the :class:`~.problem.Problem` they fill, by concern: :mod:`.variables` (the
  design vector), :mod:`.rows` and :mod:`.row_values` (the constraint rows, their values and Jacobians),
  :mod:`.objective`; the functions of the curves in :mod:`.rowfuncs`, the numbers in :mod:`.margins`, the
  grids in :mod:`.grids`;
* :mod:`.solve`: SLSQP from several starts as tasks of :func:`glidecore.analysis.tasks.run_tasks`, the
  homotopy in the limits, the refinement, the size limits; :mod:`.start` one start (with the elastic problem
  that says what is left unmet, no proof), :mod:`.results` what the starts found and the verdicts;
* :mod:`.output`: the designed curves as a species file and CSV with their provenance, and as the same
  species in memory;
* :mod:`.verify`: every target checked by glide's own analysis of the written species, and the robustness
  to small smooth perturbations;
* :mod:`.switch`: the switch scenario of a hysteresis design in fmpy and libcosim;
* :mod:`.certify`: proofs that a design cannot be met (an LP of the linear rows and its irreducible
  infeasible subset, targets that contradict each other);
* :mod:`.refine`: the dense probe and the refined grids, when glide's analysis finds a violation between
  grid points;
* :mod:`.planted`: design problems with a known solution (the planted benchmark, benchmarks/design_bench.py);
* :mod:`.page`: the design's report page; :mod:`.run`: the whole pipeline of ``glide design``;
  :mod:`.bench`: the solver's benchmark.

::

    from glidecore.design import run_design, example
    res = run_design("squirrel_switch", out="designs")     # or a design file's path
    res.status, [r.as_dict() for r in res.verification]
"""

import importlib

#: public name -> submodule (names of submodules, such as solve and verify, stay the modules)
_EXPORTS = {"run_design": "run", "DesignResult": "run", "load_design": "spec", "parse_design": "spec",
            "example": "spec", "examples": "spec", "DesignSpec": "spec", "prepare": "solve",
            "robustness": "verify", "run_switch": "switch"}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'glidecore.design' has no attribute {name!r}")
