"""The sections of a species page on how sure its results are: the pitch histories of the filmed trials (the
kinematic squirrel's page), the bootstrap or the digitisation check, and the evidence ensemble's summary."""

from __future__ import annotations

import numpy as np

from . import species_figures as sf
from .species_facts import command_name


def pitch_history_section(sp, model, diag, files_dir, data_dir=None) -> dict:
    """The pitch histories of the 15 filmed trials with the pooled coefficients (the kinematic squirrel's page
    only; issue 23): a table, the mean pitch with its interval, an overview figure and, per trial, the history,
    its path over the bifurcation diagram and its velocity polar diagram at its mean pitch. The 45 figures of
    the trials are SVG files in ``files_dir/pitch_histories/`` (inline they would add 5.6 MB to the page).
    ``{"na": why}`` elsewhere, or when the fits fail (the page never fails because of this section)."""
    import logging

    if sp.id != "kinematic_squirrel":
        return {"na": "Pitch histories are estimated for the filmed glides, on the kinematic squirrel's page "
                      "(glide pitch-history TRIAL --coefficients SPECIES fits them with any species' curves)."}
    from ..analysis.pitch_history import trial_histories
    from . import pitch_history_figures as pf

    try:
        import os

        # the longest section of any page (15 fits of about 10 s): its trials on two cores
        res = trial_histories(species=model, data_dir=data_dir, jobs=min(2, os.cpu_count() or 1))
    except Exception as exc:  # noqa: BLE001  the section says why; the rest of the page stands
        logging.getLogger(__name__).warning("species %s: the pitch histories failed: %s", sp.id, exc)
        return {"na": f"The pitch histories could not be computed: {exc}"}
    d = res.as_dict(series=False)
    trials = []
    for h in res.histories:
        name = f"pitch_histories/trial_{int(h.trial)}"
        what = f"trial {int(h.trial)}"
        trials.append({"trial": h.trial, "summary": h.summary(),
                       "history": sf.link(pf.history_figure(h), files_dir, sp.id, name + "_history",
                                          f"pitch history and velocities of {what}"),
                       "bifurcation": sf.link(pf.bifurcation_path_figure(h, model, diag), files_dir, sp.id,
                                              name + "_bifurcation",
                                              f"{what} on the pitch bifurcation diagram"),
                       "vpd": sf.link(pf.vpd_history_figure(h, model, data_dir=data_dir), files_dir, sp.id,
                                      name + "_vpd", f"{what} on the velocity polar diagram")})
    h0 = res.histories[0]
    return {"rows": d["rows"], "mean_pitch_deg": d["mean_pitch_deg"],
            "mean_pitch_interval_deg": d["mean_pitch_interval_deg"],
            "binned_mean_pitch_deg": d["binned_mean_pitch_deg"],
            "binned_mean_pitch_interval_deg": d["binned_mean_pitch_interval_deg"],
            "constant_pitch_deg": d["constant_pitch_deg"], "constant_pitch_interval_deg": d["constant_pitch_interval_deg"],
            "mean_error_reduction": d["mean_error_reduction"], "knot_spacing_s": h0.spline.spacing,
            "window_deg": list(h0.effort.window_deg),
            "unreliable": [int(h.trial) for h in res.histories if h.fit_check is not None and not h.fit_check.reliable],
            "overview": sf.embed(pf.overview_figure(res.histories), f"{sp.id}-pitch-histories"), "trials": trials,
            "command": f"glide pitch-history all --out pitch_histories{'' if data_dir is None else ' --data ' + str(data_dir)}"}


#: resamples of the uncertainty shown on a report page (glide uncertainty computes more: default 1000)
REPORT_RESAMPLES = 200


def uncertainty_section(sp, data_dir=None, digitisation=None, ev=None) -> dict | None:
    """The bootstrap (kinematic squirrel) or the digitisation check (species fitted to digitised points:
    ``digitisation`` = ('relative', f) or ('absolute', (e_cl, e_cd)), default the species file's setting, else
    2 % of each point's magnitude), with REPORT_RESAMPLES resamples, serially; None where neither applies
    (constants, single trials). A check that cannot be computed gives ``{"na": why}``: the page never fails
    because of its uncertainty section."""
    import logging

    from ..analysis.uncertainty import bootstrap_kinematic, describe_error, digitisation_check

    asked = digitisation is not None  # the report's --digitisation-error, over the species' own error model
    try:
        if sp.kinematics is not None and sp.trial is None:
            r = bootstrap_kinematic(REPORT_RESAMPLES, seed=0, data_dir=data_dir)
            what = (f"{REPORT_RESAMPLES} bootstrap resamples of the {len(r.trials)} filmed trials (seed 0; "
                    f"more with: glide uncertainty {command_name(sp)})")
        elif sp.recipe is not None:
            errors = sp.point_errors(data_dir)
            points = errors.as_dict()
            if digitisation is None and errors.kind == "computed":
                return {"points": points, "method": "", "computed": True, "evidence": _evidence_summary(ev)}
            if digitisation is None and errors.kind == "measured":
                if np.ndim(errors.size[0]) or np.ndim(errors.size[1]):
                    return {"points": points, "method": "", "computed": False, "evidence": _evidence_summary(ev),
                            "na_check": "the refits with the standard deviation of each point are the evidence "
                                        "ensemble's (the table above); no separate check"}
                digitisation = ("absolute", tuple(float(x) for x in errors.size))
            kind, size = digitisation or sp.digitisation or ("relative", 0.02)
            r = digitisation_check(sp, REPORT_RESAMPLES, size if kind == "relative" else None, seed=0,
                                   data_dir=data_dir, absolute=size if kind == "absolute" else None)
            what = (f"{REPORT_RESAMPLES} refits with {describe_error(r.error)} (seed 0; more with: glide "
                    f"uncertainty {command_name(sp)})")
            if errors.kind == "measured" and digitisation == ("absolute", tuple(float(x) for x in errors.size)):
                what = what.replace("digitisation errors", "measurement errors (the sd of the species file)")
        else:
            return None
        d = r.as_dict()
    except Exception as exc:  # noqa: BLE001  the section says why; the rest of the page stands
        logging.getLogger(__name__).warning("species %s: the uncertainty section failed: %s", sp.id, exc)
        return {"na": f"The uncertainty analysis could not be computed: {exc}"}
    s = d["summary"]
    if not s["succeeded"]:
        return {"na": f"The uncertainty analysis has no result: all {s['resamples']} resamples failed ("
                      + "; ".join(s["failures"][:2]) + ")."}
    points = sp.point_errors(data_dir).as_dict()
    if asked and sp.recipe is not None:
        points = dict(points, text=describe_error(r.error) + " (as asked for this report)")
    return {"method": what, "summary": s, "features": d["features"], "bands": d["bands"],
            "sem_comparison": d["sem_comparison"], "points": points, "evidence": _evidence_summary(ev)}


def _evidence_summary(ev) -> dict | None:
    if ev is None:
        return None
    d = ev.as_dict()
    return {k: d[k] for k in ("members", "succeeded", "failed", "fits", "seconds", "robust_at")}
