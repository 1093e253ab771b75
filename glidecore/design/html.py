"""What Jupyter shows for a design's outcome: the ``_repr_html_`` of :class:`glidecore.design.run.DesignResult`.

The status and the numbers ``glide design`` prints (the solver's counts, the change of the curves, the
verification rows, robustness and the switch scenario), angles in degrees and the changes of CD in percent as in
its text; every text (the design's name, a target's name, a message) escaped by :mod:`glidecore.io.html_repr`.
Long lists are cut at :data:`HTML_ROWS` rows, the rest counted in the caption.
"""

from __future__ import annotations

from pathlib import Path

from ..io.html_repr import html_table, key_value_table, repr_block

#: most rows of one table (verification rows, robustness targets)
HTML_ROWS = 30


def _caption(what: str, shown: int, total: int) -> str:
    return f"{what} (the first {shown} of {total})" if total > shown else what


def design_html(res) -> str:
    """The ``_repr_html_`` of one :class:`DesignResult`."""
    about = [("design", res.name, ""), ("status", res.status, ""), ("design file", Path(res.spec_path).name, ""),
             ("design file's SHA-256", res.sha256, "")]
    st = res.solver or {}
    for key, label in (("starts", "starts"), ("feasible_starts", "feasible starts"), ("evaluations", "evaluations"),
                       ("variables", "variables"), ("rows", "constraint rows"), ("objective", "objective")):
        if key in st:
            about.append((label, st[key], ""))
    c = res.change or {}
    if c:
        about += [("RMS change of CL", c["cl_rms"], ""), ("largest |change of CL|", c["cl_max_abs"], ""),
                  ("angle of attack of the largest CL change", c["cl_max_at_deg"], "deg"),
                  ("RMS relative change of CD", 100 * c["cd_rms_relative"], "%"),
                  ("largest relative change of CD", 100 * c["cd_max_relative"], "%"),
                  ("angle of attack of the largest CD change", c["cd_max_relative_at_deg"], "deg")]
    about += [("folder", res.folder, ""), ("files written", len(res.files), ""),
              ("seconds", sum(res.seconds.values()) if res.seconds else None, "s")]
    parts = [key_value_table(about)]
    rows = res.verification
    k = min(len(rows), HTML_ROWS)
    parts.append(html_table([("target", ""), ("check", ""), ("wanted", ""), ("achieved", ""), ("met", "")],
                            [(r.target, r.what, r.wanted, r.achieved, bool(r.met)) for r in rows[:k]],
                            caption=_caption("verification by glide's analysis of the designed species", k,
                                             len(rows)) if rows else None))
    if res.robustness:
        r = res.robustness
        targets = r.get("targets", [])
        k = min(len(targets), HTML_ROWS)
        parts.append(html_table([("target", ""), ("met as stated", "%"), ("survives", "%")],
                                [(t["target"], 100 * t["frequency"], 100 * t["survives"]) for t in targets[:k]],
                                caption=_caption(f"robustness over {r.get('samples')} smooth perturbations", k,
                                                 len(targets))))
    if res.switch:
        parts.append(html_table([("host", ""), ("FMU", ""), ("passed", ""), ("note", "")],
                                [(s.host, s.fmu, bool(s.passed), s.note) for s in res.switch],
                                caption="the switch scenario"))
    notes = [res.message] if res.message else []
    if res.infeasible is not None:
        notes += [f"{res.infeasible.verdict}: {res.infeasible.message}", *res.infeasible.lines()]
    return repr_block(f"Design {res.name}: {res.status}", *parts, notes=notes)
