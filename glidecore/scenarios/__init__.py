"""Scenarios: the paper's dynamics run on the glide FMUs (fmpy, libcosim), each checked against glidecore's
analysis.

* :mod:`.spec` -- the scenario files (TOML) and the library shipped in ``library/``;
* :mod:`.hosts` -- one launch in fmpy or libcosim;
* :mod:`.checks` -- what each kind of scenario expects (from the analysis) and measures;
* :mod:`.run` -- running, CSVs and plots, results.
"""

from .spec import EXPECT_KINDS, Scenario, library, load_scenario, parse_scenario

__all__ = ["EXPECT_KINDS", "Scenario", "library", "load_scenario", "parse_scenario"]
