"""The design's own report page, ``NAME_design.html``: what was wanted and what glide's analysis of the
written species achieved, with the curves before and after, the bifurcation diagram and the velocity polar
diagrams at the targets' pitches (targets drawn wanted against achieved), the switch scenario, the
robustness frequencies, the solver's numbers and the provenance. One self-contained file (inline SVG, or
2x PNG for large figures), escaped by jinja2; the species' ordinary report page is in ``report/``. The
figures are also written as PNG files into ``figures/`` (the README's images are made from them).
"""

from __future__ import annotations

import math
from pathlib import Path

from jinja2 import Environment, select_autoescape

from .. import __version__
from ..io.output import figure_png, output_folder, write_atomic
from ..io.paths import under

DEG = 180.0 / math.pi

TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{{ name }}: a designed glider</title>
<style>
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; } .no { color: #b00; font-weight: bold; } .yes { color: #070; }
svg.fig, img.fig { width: 100%; height: auto; } figure { margin: 1em 0; } figcaption { font-size: 0.85em; color: #555; }
code { background: #f5f5f5; padding: 0 0.2em; }
</style></head><body>
<h1>{{ name }}: a designed glider</h1>
<p>{{ description }}</p>
<p>Designed by <code>glide design</code> (glide {{ version }}) from <code>{{ design_file }}</code> (SHA-256
<code>{{ sha256[:16] }}</code>&hellip;), base curves: {{ base }}. Status: <b>{{ status }}</b>. The species file
<code>{{ name }}.toml</code> (curves in <code>{{ name }}.csv</code>) works with every <code>glide</code> command;
its ordinary report page is <a href="report/{{ name }}.html">report/{{ name }}.html</a>.</p>

<h2>Targets: wanted and achieved</h2>
<p>Checked by glide's own analysis (<code>equilibria</code>, <code>critical_points</code>, <code>basins</code>) of the
designed species as a user species (fitted from the points its written file holds), not by the optimiser.</p>
<table><tr><th>target</th><th>check</th><th>wanted</th><th>achieved</th><th>met</th></tr>
{% for r in rows %}<tr><td>{{ r.target }}</td><td>{{ r.what }}</td><td>{{ r.wanted }}</td><td>{{ r.achieved }}</td>
<td class="{{ 'yes' if r.met else 'no' }}">{{ 'yes' if r.met else 'NO' }}</td></tr>
{% endfor %}</table>

<h2>The curves before and after</h2>
<p>Change of the curves: RMS &Delta;C<sub>L</sub> {{ '%.4f' % change.cl_rms }} (largest {{ '%.4f' % change.cl_max_abs }}
at {{ '%.1f' % change.cl_max_at_deg }} deg), RMS &Delta;C<sub>D</sub>/C<sub>D</sub> {{ '%.2f' % (100 * change.cd_rms_relative) }} %
(largest {{ '%.1f' % (100 * change.cd_max_relative) }} % at {{ '%.1f' % change.cd_max_relative_at_deg }} deg).</p>
<figure>{{ figs.curves | safe }}<figcaption>Base (dashed) and designed (solid) lift, drag and lift-to-drag ratio;
dotted: the targets' angles of attack.</figcaption></figure>

<h2>Bifurcation diagram</h2>
<figure>{{ figs.bifurcation | safe }}<figcaption>The written species' equilibrium glide angles against pitch
(coloured by type), the base's branch dashed; open red circles: wanted equilibria; dashed red lines: wanted fold
pitches; shaded: the targets' pitch windows.</figcaption></figure>

{% if vpds %}<h2>Velocity polar diagrams at the targets' pitches</h2>
{% for v in vpds %}<figure>{{ v.html | safe }}<figcaption>{{ v.caption }}</figcaption></figure>{% endfor %}{% endif %}

{% if switch %}<h2>The switch scenario</h2>
<p>The designed FMU (FMI 2 co-simulation) launched on {{ switch[0].expected.state_a }}, the pitch stepped across the
hysteresis window and back, and ramped slowly out and back (generated scenario
<code>scenarios/switch_{{ name }}.toml</code>).</p>
<table><tr><th>FMU</th><th>host</th><th>passed</th><th>glide angle before the step up / down / at the end (deg)</th>
<th>wanted (deg)</th><th>settling time up / down</th><th>ramp: switch up / down at pitch (deg)</th><th>folds (deg)</th></tr>
{% for s in switch %}<tr><td>{{ s.fmu }}</td><td>{{ s.host }}</td><td class="{{ 'yes' if s.passed else 'no' }}">{{ 'yes' if s.passed else 'NO' }}</td>
<td>{{ '%.4f' % s.measured.gamma_before_step_up_deg }} / {{ '%.4f' % s.measured.gamma_before_step_down_deg }} / {{ '%.4f' % s.measured.gamma_end_deg }}</td>
<td>{{ '%.4f' % s.expected.gamma_a_deg }} / {{ '%.4f' % s.expected.gamma_b_deg }} / {{ '%.4f' % s.expected.gamma_a_deg }}</td>
<td>{{ '%.2f' % s.measured.settling_time_up }} / {{ '%.2f' % s.measured.settling_time_down }}</td>
<td>{{ '%.3f' % s.measured.ramp_switch_up_at_pitch_deg }} / {{ '%.3f' % s.measured.ramp_switch_down_at_pitch_deg }}</td>
<td>{{ '%g' % s.expected.fold_up_deg }} / {{ '%g' % s.expected.fold_down_deg }}</td></tr>{% endfor %}</table>
{% if figs.switch %}<figure>{{ figs.switch | safe }}<figcaption>Left: glide angle against time, the pitch dotted (right axis);
right: the slow ramp's glide angle against pitch, the wanted folds dashed.</figcaption></figure>{% endif %}{% endif %}

{% if robustness %}<h2>Robustness</h2>
<p>{{ robustness.samples }} random {{ robustness.perturbation }}; {{ robustness.succeeded }} refits succeeded.</p>
<table><tr><th>target</th><th>met as stated</th><th>survives (type right, within {{ robustness.survives_deg }} deg)</th>
<th>5-95 % of the achieved values</th></tr>
{% for t in robustness.targets %}<tr><td>{{ t.target }}: {{ t.description }}</td>
<td>{{ '%.0f' % (100 * t.frequency) }} % ({{ t.n }} of {{ t.n_ok }})</td>
<td>{{ '%.0f' % (100 * t.survives) }} % ({{ t.n_survives }} of {{ t.n_ok }})</td>
<td>{% for k, v in t.intervals_5_95.items() %}{{ k }}: {{ '%.3f' % v[0] }} to {{ '%.3f' % v[1] }}<br>{% endfor %}</td></tr>
{% endfor %}</table>{% endif %}

<h2>Solver and provenance</h2>
<table>
<tr><td>method</td><td>{{ solver.method }}, {{ solver.starts }} starts ({{ solver.feasible_starts }} feasible), executor {{ solver.executor }}</td></tr>
<tr><td>chosen start</td><td>{{ solver.chosen_start }}: {{ solver.iterations }} iterations, objective {{ '%.6g' % solver.objective }}</td></tr>
<tr><td>problem</td><td>{{ solver.variables }} variables, {{ solver.rows }} constraint rows</td></tr>
<tr><td>evaluations</td><td>{{ solver.evaluations }} ({{ '%.0f' % solver.evaluations_per_second }} per second of solver time)</td></tr>
{% for e in extras %}<tr><td>{{ e.name }}</td><td>{{ '%.4f' % e.value }} {{ e.unit }}</td></tr>{% endfor %}
</table>
<p>Files: {% for f in files %}<code>{{ f }}</code>{{ ', ' if not loop.last }}{% endfor %}.</p>
</body></html>
"""


def marks(spec, model) -> list[dict]:
    """The targets as figure marks (see :mod:`glidecore.report.design_figures`), with the speed glide finds at
    each wanted equilibrium (for the VPDs)."""
    from ..analysis.equilibria import equilibria

    out = []
    for t in spec.targets:
        v = t.values
        if t.kind == "equilibrium":
            eqs = equilibria(model, math.radians(v["pitch_deg"]))
            e = min(eqs, key=lambda q: abs(q.gamma * DEG - v["gamma_deg"])) if eqs else None
            out.append({"kind": "point", "pitch": v["pitch_deg"], "gamma": v["gamma_deg"], "label": t.name,
                        "type": v["type"], "v": None if e is None else e.v})
        elif t.kind == "bistable":
            p1, p2 = v["pitch_deg"]
            out += [{"kind": "fold", "pitch": p1, "label": t.name}, {"kind": "fold", "pitch": p2, "label": t.name},
                    {"kind": "window", "lo": p1, "hi": p2, "label": f"{t.name}: bistable"}]
        elif t.kind in ("no_saddle", "hopf", "sensitivity"):
            a, b = v["pitch_deg"]
            if b - a < 0.2:
                a, b = a - 0.1, b + 0.1
            out.append({"kind": "window", "lo": a, "hi": b, "label": f"{t.name}: {t.kind.replace('_', ' ')}"})
    return out


def figures(spec, res, base, model, vpd_pitches=None):
    """The design's figures as Matplotlib Figures: {'curves', 'bifurcation', 'switch'?} and [(pitch, vpd fig)]."""
    from ..analysis.bifurcation import critical_points
    from ..analysis.vpd import velocity_polar_diagram
    from ..report import design_figures as F

    mk = marks(spec, model)
    alphas = [t.values["pitch_deg"] + t.values["gamma_deg"] for t in spec.targets if t.kind == "equilibrium"]
    out = {"curves": F.curves_figure(base, model, alphas, f"{spec.name}: the curves before and after"),
           "bifurcation": F.bifurcation_figure(model, critical_points(model), mk, critical_points(base),
                                               f"{spec.name}: bifurcation diagram, targets wanted (red) and "
                                               "achieved")}
    if res.switch:
        from .switch import states

        st = states(spec, model)
        t = spec.bistable()
        runs = [(f"{'native' if '_native_' in s.fmu else 'Python'} FMU, {s.host}, {label}", run)
                for s in res.switch for label, run in s.runs]
        out["switch"] = F.switch_figure(runs, st[0], st[1], t.values["pitch_deg"] if t else (),
                                        f"{spec.name}: the switch scenario")
    if vpd_pitches is None:
        vpd_pitches = sorted({t.values["pitch_deg"] for t in spec.targets if t.kind in ("equilibrium", "basin")})
    vpds = []
    for p in vpd_pitches[:4]:
        d = velocity_polar_diagram(model, math.radians(p), orbits=False)
        pm = [m for m in mk if m["kind"] == "point" and abs(m["pitch"] - p) < 1e-9]
        vpds.append((p, F.vpd_with_targets(d, pm, f"{spec.name} at pitch {p:g} deg")))
    return out, vpds


def design_page(folder: Path, spec, res, base, model) -> Path:
    """Write ``NAME_design.html`` and ``figures/*.png`` into ``folder``; returns the page's path."""
    from ..report.species_figures import embed

    figs, vpds = figures(spec, res, base, model)
    fdir = output_folder(Path(folder) / "figures")
    for key, fig in figs.items():
        write_atomic(under(fdir, f"{spec.name}_{key}.png"), figure_png(fig))
    for p, fig in vpds:
        write_atomic(under(fdir, f"{spec.name}_vpd_{p:g}.png".replace("-", "m")), figure_png(fig))
    html_figs = {k: embed(f, f"{spec.name}-{k}")["html"] for k, f in figs.items()}
    html_figs.setdefault("switch", "")
    vp = [{"html": embed(f, f"{spec.name}-vpd-{k}")["html"],
           "caption": f"Velocity polar diagram at pitch {p:g} deg; open red circles: the wanted equilibria "
                      "(at the speed glide finds on their ray)"} for k, (p, f) in enumerate(vpds)]
    files = sorted(str(q.relative_to(folder)) for q in Path(folder).rglob("*") if q.is_file())
    env = Environment(autoescape=select_autoescape(default=True, default_for_string=True))
    html = env.from_string(TEMPLATE).render(
        name=spec.name, description=spec.description, version=__version__, design_file=Path(spec.path).name,
        sha256=spec.sha256, base=spec.base_label(), status=res.status, rows=res.verification, change=res.change,
        figs=html_figs, vpds=vp, switch=res.switch, robustness=res.robustness, solver=res.solver, extras=res.extras,
        files=files + [f"{spec.name}_design.html", f"{spec.name}_design.json"])
    return write_atomic(under(folder, f"{spec.name}_design.html"), html)
