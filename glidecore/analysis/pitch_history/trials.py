"""Pitch histories of several filmed trials (default: the 15 of the pooled fit, SI section 4) and the mean pitch
over them with its Student-t interval.

Angles in degrees in the results; part of :mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError
from ...species import coefficients_of, species_name
from .film import DEFAULT_SPECIES, selected_trials
from .fit import pitch_history
from .pitch import DEG
from .result import critical_pitches


# --- the 15 trials --------------------------------------------------------------------------------------------
@dataclass
class TrialHistories:
    """Pitch histories of several filmed trials and the mean pitch over them (deg) with its 95 % interval
    (Student t over the trials' time-mean pitches; and over their means on the samples of the kinematics'
    glide-angle bins, 10-44 deg, the samples the pooled fit was made from)."""

    histories: list
    species: str
    mean_pitch_deg: float
    mean_pitch_interval_deg: tuple
    binned_mean_pitch_deg: float
    binned_mean_pitch_interval_deg: tuple
    constant_pitch_deg: float
    constant_pitch_interval_deg: tuple
    mean_error_reduction: float | None

    def _repr_html_(self) -> str:
        """The means over the trials with their intervals (deg) and one row per trial (what Jupyter shows;
        :mod:`glidecore.analysis.pitch_history.html`)."""
        from .html import trials_html

        return trials_html(self)

    def rows(self) -> list[dict]:
        return [h.summary() for h in self.histories]

    def as_dict(self, series: bool = False) -> dict:
        return {"species": self.species, "trials": [h.trial for h in self.histories],
                "mean_pitch_deg": self.mean_pitch_deg, "mean_pitch_interval_deg": list(self.mean_pitch_interval_deg),
                "binned_mean_pitch_deg": self.binned_mean_pitch_deg,
                "binned_mean_pitch_interval_deg": list(self.binned_mean_pitch_interval_deg),
                "constant_pitch_deg": self.constant_pitch_deg,
                "constant_pitch_interval_deg": list(self.constant_pitch_interval_deg),
                "mean_error_reduction": self.mean_error_reduction, "rows": self.rows(),
                "histories": [h.as_dict(series=series) for h in self.histories]}


def mean_interval(values, level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Mean and its Student-t interval."""
    from scipy import stats

    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    m = float(v.mean())
    if v.size < 2:
        return m, (m, m)
    half = float(stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return m, (m - half, m + half)


def trial_histories(trials=None, species=DEFAULT_SPECIES, data_dir=None, progress: bool = False, jobs: int = 1,
                    **kwargs) -> TrialHistories:
    """:func:`pitch_history` of every trial (default: the 15 of the pooled fit), with a progress bar.

    ``jobs``: trials fitted in parallel worker processes (1: in this process); the histories are the same
    numbers either way (each trial's fit is independent), in the order of ``trials``."""
    from tqdm import tqdm

    if not (isinstance(jobs, int) and not isinstance(jobs, bool) and jobs >= 1):
        raise ParameterError(f"jobs must be a whole number >= 1, got {jobs!r}")
    numbers = selected_trials(data_dir) if trials is None else [int(n) for n in trials]
    model = coefficients_of(species, data_dir)
    crit = critical_pitches(model)
    bar = tqdm(total=len(numbers), desc="pitch histories", unit="trial", disable=not progress, leave=False)
    try:
        if jobs == 1 or len(numbers) <= 1:
            out = []
            for n in numbers:
                out.append(pitch_history(n, model, critical=crit, data_dir=data_dir, **kwargs))
                bar.update(1)
        else:
            from ...io.processes import run_in_pool

            done = {}

            def collect(n, fut):
                done[n] = fut.result()
                bar.update(1)

            run_in_pool(jobs, pitch_history, [(n, (n, model), dict(critical=crit, data_dir=data_dir, **kwargs))
                                              for n in numbers], collect)
            out = [done[n] for n in numbers]  # in the order of the trials
    finally:
        bar.close()
    name = species_name(species) or getattr(model, "name", "")
    for h in out:
        h.species = name
    m, iv = mean_interval([h.effort.mean_deg for h in out])
    mb, ivb = mean_interval([h.binned_mean_pitch() * DEG for h in out])
    mc, ivc = mean_interval([h.constant_pitch * DEG for h in out])
    reds = [h.error_reduction for h in out if h.error_reduction is not None]
    return TrialHistories(out, name, m, iv, mb, ivb, mc, ivc, float(np.mean(reds)) if reds else None)
