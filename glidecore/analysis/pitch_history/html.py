"""What Jupyter shows for a pitch history and for several trials' histories (``_repr_html_`` of
:class:`~glidecore.analysis.pitch_history.result.PitchHistory` and
:class:`~glidecore.analysis.pitch_history.trials.TrialHistories`).

SI units (s, m, m/s), angles in degrees as in their text and ``as_dict``; every text (a label, a species' name,
the fit check's line) escaped by :mod:`glidecore.io.html_repr`. The per-sample series are summarised (their
count and time range, the first :data:`HTML_ROWS` samples), never listed whole. Part of
:mod:`glidecore.analysis.pitch_history`.
"""

from __future__ import annotations

import numpy as np

from ...io.html_repr import html_table, key_value_table, repr_block
from .pitch import DEG

#: most samples (of a history) or trials (of several) listed; the rest are counted in the caption
HTML_ROWS = 5
#: most trials listed in the table of several trials' histories
HTML_TRIALS = 20

_COMPARED = (("history", "the pitch history"), ("pitch_0", "pitch 0"), ("constant", "best constant pitch"))


def history_html(h) -> str:
    """The ``_repr_html_`` of one :class:`PitchHistory`: its pitch summary, fit, RMS errors and first samples."""
    e, c = h.effort, h.comparisons
    reduction = ("n/a (pitch 0 fits within the film's noise)" if h.error_reduction is None
                 else 100 * h.error_reduction)
    about = [("glide", h.label, ""), ("species", h.species, ""), ("trial", h.trial, ""),
             ("residuals", h.data_kind, ""), ("samples", int(np.size(h.t)), ""), ("duration", h.duration, "s")]
    if e is not None:
        about += [("mean pitch", e.mean_deg, "deg"), ("pitch min, max", [e.min_deg, e.max_deg], "deg"),
                  ("integral of |d theta/dt|", e.total_variation_deg, "deg"),
                  ("largest |d theta/dt|", e.max_rate_deg_s, "deg/s")]
    about += [("best constant pitch", h.constant_pitch * DEG, "deg"),
              ("its standard deviation", h.constant_sd * DEG, "deg"),
              ("error removed (of pitch 0's speed error)", reduction, "" if h.error_reduction is None else "%"),
              ("roughness weight", h.lam, "s^3/rad^2"), ("noise scale kappa^2", h.kappa2, ""),
              ("launch (x0, z0)", list(np.asarray(h.launch, float)[:2]), "m"),
              ("launch (vx0, vz0)", list(np.asarray(h.launch, float)[2:]), "m/s")]
    errors = html_table([("model", ""), ("x", "m"), ("z", "m"), ("vx", "m/s"), ("vz", "m/s"), ("speed", "m/s"),
                         ("outside the data range", "s")],
                        [(name, m.rms_x, m.rms_z, m.rms_vx, m.rms_vz, m.rms_v, m.outside_s)
                         for key, name in _COMPARED if (m := c.get(key)) is not None],
                        caption="RMS errors against the film")
    n = int(np.size(h.t))
    k = min(n, HTML_ROWS)
    lo, hi = h.band()
    first = html_table([("t", "s"), ("pitch", "deg"), ("95 % band low", "deg"), ("95 % band high", "deg"),
                        ("film glide angle", "deg")],
                       [(h.t[i], h.theta[i] * DEG, lo[i] * DEG, hi[i] * DEG, h.film.gamma[i] * DEG) for i in range(k)],
                       caption=f"the first {k} of {n} samples" if n > k else "the samples")
    notes = [h.fit_check.line()] if h.fit_check is not None else []
    return repr_block(f"Pitch history of {h.label} (SI units, angles in deg)", key_value_table(about), errors, first,
                      notes=notes)


def trials_html(th) -> str:
    """The ``_repr_html_`` of :class:`TrialHistories`: the means over the trials with their 95 % intervals and one
    row per trial (the first :data:`HTML_TRIALS`)."""
    reduction = th.mean_error_reduction
    about = key_value_table([
        ("species", th.species, ""), ("trials", len(th.histories), ""),
        ("mean pitch", th.mean_pitch_deg, "deg"), ("its 95 % interval", list(th.mean_pitch_interval_deg), "deg"),
        ("mean pitch on the 10-44 deg glide-angle bins", th.binned_mean_pitch_deg, "deg"),
        ("its 95 % interval", list(th.binned_mean_pitch_interval_deg), "deg"),
        ("best constant pitch", th.constant_pitch_deg, "deg"),
        ("its 95 % interval", list(th.constant_pitch_interval_deg), "deg"),
        ("mean error removed", None if reduction is None else 100 * reduction, "%")])
    n = len(th.histories)
    k = min(n, HTML_TRIALS)
    rows = []
    for h in th.histories[:k]:
        e, hist = h.effort, h.comparisons.get("history")
        rows.append((h.trial, h.label, None if e is None else e.mean_deg, None if e is None else e.min_deg,
                     None if e is None else e.max_deg, h.constant_pitch * DEG, None if hist is None else hist.rms_v,
                     None if h.fit_check is None else bool(h.fit_check.reliable)))
    table = html_table([("trial", ""), ("glide", ""), ("mean pitch", "deg"), ("pitch min", "deg"),
                        ("pitch max", "deg"), ("best constant pitch", "deg"), ("speed error of the history", "m/s"),
                        ("reliable", "")], rows,
                       caption=f"the first {k} of {n} trials" if n > k else "the trials")
    return repr_block(f"Pitch histories of {n} trials ({th.species}; SI units, angles in deg)", about, table)
