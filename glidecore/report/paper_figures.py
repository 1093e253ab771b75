"""Every figure of the paper and its SI, computed from glide's own results.

Each builder returns a :class:`PaperFigure`: its panels, each with a caption
in glide's words (what is shown, with the parameter values), the numbers
behind it and a function that draws it on a matplotlib Axes. The builders
compute; :mod:`glidecore.report.figure_set` draws and writes. Figure numbers
are the paper's (1-8); the SI figures are S1 (constant coefficients), S2
(the kinematic data and their bins) and S3 (acceleration along the terminal
velocity manifold).

Angles are in degrees on every axis; velocities, times and accelerations
rescaled (eq 2.5-2.8) unless an axis says otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .bifurcation_figure import ZOOMS, bifurcation_inset, draw_bifurcation, feature_window
from .plotting import TYPE_COLOURS
from .vpd_figure import MANIFOLD_RED, PURPLE, draw_vpd, vpd_caption

DEG = 180.0 / math.pi
#: the species of figures 4-6 and their figure-5 pitches (deg), panel letters a-f
SIX = (("squirrel", (0.0, 2.0)), ("snake", (0.0, 5.0)), ("chukar", (0.0, 13.0)),
       ("sugar_glider", (0.0, 10.0)), ("dragonfly", (-10.0, -25.0)), ("flying_fish", (-10.0, -25.0)))
LETTERS = "abcdef"
ROMAN = ("i", "ii")


@dataclass
class Panel:
    """One panel: ``draw(ax)`` draws it; ``numbers`` are the values behind it (JSON-ready)."""

    figure: str
    panel: str
    caption: str
    draw: Callable
    numbers: dict = field(default_factory=dict)
    size: tuple = (5.2, 4.4)


@dataclass
class PaperFigure:
    number: str
    title: str
    panels: list[Panel]
    layout: tuple  # (rows, columns) of the composed figure


def _name(sid):
    from ..species import get_species

    return get_species(sid).name


# --- figure 1 -----------------------------------------------------------------------------------------------
def figure_1(data_dir=None) -> PaperFigure:
    """One simulated glide (flying snake, pitch 0, launched at vx = 0.3, vz = 0) and its velocity polar diagram."""
    from ..analysis.vpd import velocity_polar_diagram
    from ..simulation import simulate
    from ..species import coefficients_of
    from ..runtime.system import cartesian_rhs

    sid, pitch, v0 = "snake", 0.0, (0.45, 0.0)
    c = coefficients_of(sid, data_dir)
    r = simulate(c, v0, pitch, t_max=12.0, dt=0.01)
    ax_, az_ = cartesian_rhs(r.vx, r.vz, pitch, c, outside="extend")
    a = np.hypot(ax_, az_)
    g = r.gamma * DEG
    k_ball = int(np.argmax(g))  # the end of the ballistic phase: the largest glide angle
    # the rise: after the ballistic phase, where |a| first climbs back above 0.1 g (leaves the shading)
    low = np.flatnonzero(a[k_ball:] < 0.1)
    up = np.flatnonzero(a[k_ball + low[0]:] >= 0.1) if low.size else np.array([], int)
    rises = bool(up.size)
    k_rise = int(k_ball + low[0] + up[0]) if rises else k_ball
    from ..analysis.equilibria import equilibria

    eq = [e for e in equilibria(c, pitch) if e.type.startswith("stable")]
    g_star = eq[0].gamma * DEG if eq else None
    marks = {"t_ballistic": float(r.t[k_ball]), "gamma_max_deg": float(g[k_ball]),
             "t_acceleration_rises": float(r.t[k_rise]) if rises else None, "gamma_star_deg": g_star,
             "launch": list(v0), "status": r.status}
    d = velocity_polar_diagram(c, pitch, orbits=False, trial=False, data_dir=data_dir)
    d.species = _name(sid)

    def mark(ax, y):
        ax.plot(r.t[k_ball], y[k_ball], "o", color="black", ms=6, zorder=5, label="end of the ballistic phase")
        if rises:
            ax.plot(r.t[k_rise], y[k_rise], "o", mfc="white", color="black", ms=6, zorder=5,
                    label="acceleration rises")

    def series(ax, ys, labels, ylabel):
        for y, lab in zip(ys, labels):
            ax.plot(r.t, y, lw=1.4, label=lab)
        mark(ax, ys[0])
        ax.set_xlabel("time $\\hat t$ (rescaled)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)

    def pa(ax):
        series(ax, [r.x, r.z], ["$\\hat x$", "$\\hat z$"], "position (rescaled)")

    def pb(ax):
        series(ax, [r.vx, r.vz], ["$\\hat v_x$", "$\\hat v_z$"], "velocity (rescaled)")

    def pc(ax):
        series(ax, [a, ax_, az_], ["$|a|$", "$\\hat a_x$", "$\\hat a_z$"], "acceleration (units of g)")

    def pd(ax):
        series(ax, [g], ["$\\gamma$"], "glide angle $\\gamma$ (deg)")
        if g_star is not None:
            ax.axhline(g_star, ls="--", color="0.3", lw=1, label=f"$\\gamma^*$ = {g_star:.2f} deg")
            ax.legend(fontsize=7, frameon=False)

    def pe(ax):
        ax.plot(r.x, r.z, color="black", lw=1.3, label="glide path")
        every = np.arange(0, len(r.t), 100)  # every rescaled time unit (dt = 0.01)
        ax.plot(r.x[every], r.z[every], "x", color="tab:red", ms=5, label="every 1 time unit")
        for k in every[1:-1:5]:
            ax.annotate("", xy=(r.x[k + 1], r.z[k + 1]), xytext=(r.x[k], r.z[k]),
                        arrowprops=dict(arrowstyle="-|>", color="black", mutation_scale=10))
        ax.set_xlabel("horizontal position $\\hat x$ (rescaled)")
        ax.set_ylabel("vertical position $\\hat z$ (rescaled)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)

    def pf(ax):
        _schematic(ax)

    def pg(ax):
        draw_vpd(ax, d, nullclines=("vz",), legend=False, title="velocity polar diagram")
        ax.plot(r.vx, r.vz, color="black", lw=1.8, zorder=9, label="this glide")
        ax.plot(r.vx[k_ball], r.vz[k_ball], "o", color="black", ms=6, zorder=10)
        if rises:
            ax.plot(r.vx[k_rise], r.vz[k_rise], "o", mfc="white", color="black", ms=6, zorder=10)
        ax.legend(fontsize=7, loc="lower left", framealpha=0.85)

    cap = "flying snake, pitch 0 deg, launched at (vx, vz) = (0.45, 0) (rescaled)"
    panels = [Panel("1", "a", f"Position against time, {cap}; solid circle: maximum glide angle (end of the "
                              "ballistic phase), open circle: where the acceleration rises above 0.1 g again, along the terminal velocity manifold.", pa,
                    marks),
              Panel("1", "b", f"Velocity against time, {cap}.", pb, marks),
              Panel("1", "c", f"Acceleration against time (units of g), {cap}.", pc, marks),
              Panel("1", "d", f"Glide angle against time, {cap}; dashed: the equilibrium glide angle.", pd, marks),
              Panel("1", "e", f"Glide path, {cap}; crosses every rescaled time unit, arrows the direction of "
                              "travel.", pe, marks),
              Panel("1", "f", "Schematic of the model: a rigid glider at pitch theta, moving with velocity v at "
                              "glide angle gamma below the horizontal; angle of attack alpha = gamma + theta; "
                              "lift normal and drag opposite to the velocity, weight down.", pf, {}),
              Panel("1", "g", f"Velocity polar diagram with this glide (black), {cap}; grey: glides from other "
                              "launches; purple shading: |a| < 0.1 g around the terminal velocity manifold; "
                              "purple line: the vz nullcline; hatched: outside the data range.", pg,
                    dict(marks, equilibria=[e.as_dict() for e in d.equilibria]), (5.6, 5.4))]
    return PaperFigure("1", "Construction of the velocity polar diagram", panels, (2, 4))


def _schematic(ax):
    th, gam = math.radians(12), math.radians(25)
    body = np.array([[-1.0, 0.0], [1.0, 0.0]])
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    b = body @ R.T
    ax.plot(b[:, 0], b[:, 1], color="black", lw=6, solid_capstyle="round")
    ax.plot([-1.6, 1.6], [0, 0], ":", color="0.5", lw=1)
    vdir = np.array([math.cos(gam), -math.sin(gam)])
    lift = np.array([math.sin(gam), math.cos(gam)])

    def arrow(vec, colour, text, scale=1.2):
        ax.annotate("", xy=scale * vec, xytext=(0, 0),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.6, mutation_scale=14))
        ax.text(*(scale * vec * 1.12), text, color=colour, ha="center", va="center", fontsize=9)

    arrow(vdir, "tab:blue", "v")
    arrow(lift, "tab:green", "lift")
    arrow(-vdir * 0.6, "tab:red", "drag", scale=1.0)
    arrow(np.array([0.0, -1.0]), "0.3", "weight", scale=1.0)
    ax.text(1.25, 0.08, "$\\theta$ (pitch)", fontsize=8)
    ax.text(1.05, -0.32, "$\\gamma$ (glide angle)", fontsize=8)
    ax.text(-1.55, 0.45, "$\\alpha = \\gamma + \\theta$", fontsize=9)
    ax.set_xlim(-1.8, 1.8)
    ax.set_ylim(-1.4, 1.5)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title("the model (schematic)", fontsize=10)


# --- figure 2 -----------------------------------------------------------------------------------------------
def figure_2(data_dir=None) -> PaperFigure:
    """L/D of the snake shifted by the pitch against cot(gamma): each intersection is an equilibrium (eq 2.9)."""
    from ..analysis.equilibria import equilibria
    from ..species import coefficients_of

    c = coefficients_of("snake", data_dir)
    pitches = (-10.0, 0.0, 10.0, 20.0)
    lo, hi = c.alpha_range
    gam = np.linspace(1.0, 89.0, 881)
    eqs = {p: equilibria(c, math.radians(p)) for p in pitches}

    def draw(ax):
        for p in pitches:
            a = np.radians(gam + p)
            ok = (a >= lo) & (a <= hi)
            cl, cd = c.clcd(np.clip(a, lo, hi))
            line, = ax.plot(np.where(ok, gam, np.nan), np.where(ok, cl / cd, np.nan), lw=1.5,
                            label=f"$C_L/C_D(\\gamma + \\theta)$, $\\theta$ = {p:g} deg")
            for e in eqs[p]:
                ax.plot(e.gamma * DEG, 1 / math.tan(e.gamma), "o", color=line.get_color(), mec="black", ms=6)
        ax.plot(gam, 1 / np.tan(np.radians(gam)), color="black", lw=1.8, label="$\\cot\\gamma$")
        ax.set_ylim(-1.0, 4.0)
        ax.set_xlim(0, 90)
        ax.set_xlabel("glide angle $\\gamma$ (deg)")
        ax.set_ylabel("lift-to-drag ratio, $\\cot\\gamma$")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)

    nums = {f"{p:g}": [e.gamma * DEG for e in eqs[p]] for p in pitches}
    cap = ("Flying snake: the lift-to-drag ratio at alpha = gamma + theta for pitches " +
           ", ".join(f"{p:g}" for p in pitches) + " deg against cot(gamma); circles: the equilibria (eq 2.9), "
           + "; ".join(f"theta = {p:g}: gamma* = " + ", ".join(f"{x:.2f}" for x in nums[f'{p:g}']) + " deg"
                       for p in pitches) + ".")
    return PaperFigure("2", "Pitch as a bifurcation parameter",
                       [Panel("2", "", cap, draw, {"equilibrium_gamma_deg": nums}, (6.0, 4.4))], (1, 1))


# --- figure 3 -----------------------------------------------------------------------------------------------
def figure_3(data_dir=None) -> PaperFigure:
    """Equilibrium type in the (Delta, tau) plane of eq 2.11-2.12, with each species' branch."""
    from ..analysis.equilibria import branch

    branches = {sid: branch(sid) for sid, _ in SIX}

    def draw(ax):
        D = np.linspace(-6, 14, 400)
        T = np.linspace(-6, 12, 400)
        DD, TT = np.meshgrid(D, T)
        region = np.where(DD < 0, 0, np.where(TT > 0, np.where(TT ** 2 >= 8 * DD, 1, 2),
                                              np.where(TT ** 2 >= 8 * DD, 3, 4)))
        from matplotlib.colors import ListedColormap

        order = ["saddle", "stable node", "stable focus", "unstable node", "unstable focus"]
        cmap = ListedColormap([TYPE_COLOURS[t] for t in order])
        ax.pcolormesh(D, T, region, cmap=cmap, vmin=-0.5, vmax=4.5, alpha=0.22, shading="auto")
        dd = np.linspace(0, 14, 200)
        ax.plot(dd, np.sqrt(8 * dd), color="0.3", lw=1)
        ax.plot(dd, -np.sqrt(8 * dd), color="0.3", lw=1)
        ax.axvline(0, color="0.3", lw=1)
        ax.axhline(0, color="0.3", lw=1)
        ax.plot([1, 14], [3, 3], color="0.45", lw=5, alpha=0.6, solid_capstyle="butt",
                label="constant coefficients ($\\tau$ = 3, $\\Delta \\geq$ 1)")
        for (sid, b) in branches.items():
            ax.plot(b.delta, b.tau, lw=1.0, label=_name(sid))
        for t, (x, y) in {"saddle": (-3.5, 8), "stable node": (2, 10), "stable focus": (9, 3.5),
                          "unstable node": (2, -5), "unstable focus": (9, -3.5)}.items():
            ax.text(x, y, t, fontsize=9, ha="center", color="black")
        ax.set_xlim(D[0], D[-1])
        ax.set_ylim(T[0], T[-1])
        ax.set_xlabel("$\\Delta = (C_L/C_D)' + (C_L/C_D)^2 + 1$ (eq 2.12)")
        ax.set_ylabel("$\\tau = C_L'/C_D + 3$ (eq 2.11)")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)

    cap = ("Equilibrium type from the lift and drag curves and their slopes at the equilibrium: saddle for "
           "Delta < 0; stable (tau > 0) or unstable (tau < 0) node where tau^2 >= 8 Delta, focus where "
           "tau^2 < 8 Delta (eq 2.10-2.12). Grey bar: constant coefficients give only stable nodes and foci. "
           "Lines: the equilibrium branches of six species.")
    return PaperFigure("3", "Equilibrium type", [Panel("3", "", cap, draw, {}, (8.6, 5.0))], (1, 1))


# --- figure 4 -----------------------------------------------------------------------------------------------
def figure_4(data_dir=None) -> PaperFigure:
    from ..species import coefficients_of

    panels = []
    for letter, (sid, _) in zip(LETTERS, SIX):
        c = coefficients_of(sid, data_dir)

        def draw(ax, c=c, sid=sid):
            a = np.linspace(c.alpha_min, c.alpha_max, 400)
            cl, cd = c.clcd(a)
            ax.plot(a * DEG, cl, color="tab:blue", label="$C_L$")
            ax.plot(a * DEG, cd, color="tab:red", label="$C_D$")
            if hasattr(c, "lift"):
                ax.plot(c.lift.alpha * DEG, c.lift.values, "o", ms=3.5, mfc="none", color="tab:blue",
                        label="$C_L$ data")
                ax.plot(c.drag.alpha * DEG, c.drag.values, "s", ms=3.5, mfc="none", color="tab:red",
                        label="$C_D$ data")
            ax2 = ax.twinx()
            ax2.plot(a * DEG, cl / cd, color="tab:purple", lw=1.2, ls="--", label="$C_L/C_D$")
            ax2.set_ylabel("lift-to-drag ratio", color="tab:purple")
            ax.set_xlabel("angle of attack $\\alpha$ (deg)")
            ax.set_ylabel("force coefficient")
            ax.set_title(_name(sid), fontsize=9)
            ax.grid(alpha=0.3)
            h1, l1 = ax.get_legend_handles_labels()
            h2, l2 = ax2.get_legend_handles_labels()
            ax.legend(h1 + h2, l1 + l2, fontsize=6.5, frameon=False, loc="upper left")

        lo, hi = c.alpha_range
        panels.append(Panel("4", letter, f"{_name(sid)}: lift and drag coefficients and their ratio against "
                                         f"angle of attack ({lo * DEG:.1f} to {hi * DEG:.1f} deg); markers: "
                                         "data, lines: the spline fit.", draw,
                            {"alpha_range_deg": [lo * DEG, hi * DEG]}))
    return PaperFigure("4", "Lift, drag and lift-to-drag ratio", panels, (2, 3))


# --- figure 5 -----------------------------------------------------------------------------------------------
def _vpd_panel(fig, panel, sid, pitch_deg, caption_extra="", nullclines=("vz",), inset=False, data_dir=None,
               title=None, orbits=False):
    from ..analysis.vpd import velocity_polar_diagram

    d = velocity_polar_diagram(sid, math.radians(pitch_deg), orbits=orbits, data_dir=data_dir)
    d.species = _name(sid)

    def draw(ax):
        draw_vpd(ax, d, nullclines=nullclines, inset=inset, title=title)

    kinds = ", ".join(f"{e.type} at gamma* = {e.gamma * DEG:.2f} deg" for e in d.equilibria if d.contains(e.vx, e.vz))
    key = vpd_caption(d, inset=inset, nullclines=nullclines)  # what the panel draws, and nothing it does not
    cap = (f"Velocity polar diagram, {_name(sid)}, pitch {pitch_deg:g} deg: {kinds or 'no equilibrium in the box'}"
           f". {key[:1].upper()}{key[1:-1]}{caption_extra}.")
    nums = {"pitch_deg": pitch_deg, "equilibria": [e.as_dict() for e in d.equilibria],
            "orbits": [o.as_dict() for o, _, _ in d.orbits]}
    return Panel(fig, panel, cap, draw, nums, (5.2, 5.2))


def figure_5(data_dir=None) -> PaperFigure:
    panels = []
    for letter, (sid, pitches) in zip(LETTERS, SIX):
        for roman, p in zip(ROMAN, pitches):
            name = letter + roman
            nc = ("vz",) if name in ("bi", "ci", "cii") else ()
            panels.append(_vpd_panel("5", name, sid, p, "", nc, name == "bii", data_dir))
    return PaperFigure("5", "Velocity polar diagrams", panels, (3, 4))


# --- figure 6 -----------------------------------------------------------------------------------------------
def figure_6(data_dir=None) -> PaperFigure:
    from ..analysis.bifurcation import critical_points
    from ..species import coefficients_of

    panels = []
    for letter, (sid, pitches) in zip(LETTERS, SIX):
        c = coefficients_of(sid, data_dir)
        diag = critical_points(c)
        th = diag.branch.theta * DEG
        full = (float(np.nanmin(th)) - 2, float(np.nanmax(th)) + 2, 0.0, 90.0)
        window = feature_window(diag, pitches)
        zoom = ZOOMS.get(sid)
        if zoom:
            feats = [f.gamma * DEG for f in diag.folds if zoom[0] <= f.pitch * DEG <= zoom[1]]
            feats += [h.gamma * DEG for h in diag.hopf if zoom[0] <= h.pitch * DEG <= zoom[1]]
            zoom = (zoom[0], zoom[1], min(feats) - 3, max(feats) + 3) if feats else None

        def draw(ax, c=c, diag=diag, pitches=pitches, zoom=zoom, sid=sid, window=window, full=full):
            draw_bifurcation(ax, c, diag, pitches, zoom=(window[0], window[1], 0.0, 90.0))
            ax.set_title(_name(sid), fontsize=9)
            ax.legend(fontsize=6, loc="upper right", framealpha=0.9)
            bifurcation_inset(ax, c, diag, [0.05, 0.06, 0.36, 0.3], full, "the whole branch")
            if zoom:
                ins = bifurcation_inset(ax, c, diag, [0.07, 0.6, 0.34, 0.3], zoom,
                                        f"zoom: {zoom[0]:g} to {zoom[1]:g} deg")
                ax.indicate_inset_zoom(ins, edgecolor="0.3")

        cap = (f"Pitch bifurcation diagram, {_name(sid)}: equilibrium glide angle against pitch, "
               f"{window[0]:.1f} to {window[1]:.1f} deg (inset: the whole branch, {np.nanmin(th):.1f} to "
               f"{np.nanmax(th):.1f} deg), coloured by type (cool: attracting, warm: repelling); diamonds: folds "
               "at " + (", ".join(f"{f.pitch * DEG:.3f}" for f in diag.folds) or "none") +
               " deg; stars: Hopf points at " + (", ".join(f"{h.pitch * DEG:.3f}" for h in diag.hopf) or "none") +
               f" deg; dashed: the pitches of figure 5 ({', '.join(f'{p:g}' for p in pitches)} deg) with arrows in "
               "the passive direction of the glide angle; grey: angles of attack without data"
               + (f"; second inset: {zoom[0]:g} to {zoom[1]:g} deg" if zoom else "") + ".")
        panels.append(Panel("6", letter, cap, draw, diag.as_dict() | {"branch": None}, (5.4, 4.4)))
    return PaperFigure("6", "Pitch bifurcation diagrams", panels, (2, 3))


# --- figure 7 -----------------------------------------------------------------------------------------------
def figure_7(data_dir=None) -> PaperFigure:
    from ..aero.kinematics import analyse
    from ..analysis.bifurcation import critical_points
    from ..analysis.orbits import orbit_branches
    from ..species import coefficients_of, get_species

    sp = get_species("kinematic_squirrel")
    c = coefficients_of(sp, data_dir)
    res = analyse(path=sp.data_files(data_dir)[0])
    bins = [b for b in res.bins if b.n > 0]

    def pa(ax):
        a = np.linspace(c.alpha_min, c.alpha_max, 300)
        cl, cd = c.clcd(a)
        ga = np.array([b.gamma_mean for b in bins]) * DEG  # pitch 0: alpha = gamma
        ax.errorbar(ga, [b.cl_mean for b in bins], yerr=[b.cl_sem for b in bins], fmt="o", color="tab:blue",
                    ms=4, capsize=2, label="$C_L$ bin mean $\\pm$ s.e.m.")
        ax.errorbar(ga, [b.cd_mean for b in bins], yerr=[b.cd_sem for b in bins], fmt="s", color="tab:red",
                    ms=4, capsize=2, label="$C_D$ bin mean $\\pm$ s.e.m.")
        ax.plot(a * DEG, cl, color="tab:blue", label="$C_L$ spline")
        ax.plot(a * DEG, cd, color="tab:red", label="$C_D$ spline")
        ax.set_xlabel("angle of attack $\\alpha$ (deg)")
        ax.set_ylabel("force coefficient")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, frameon=False)

    diag = critical_points(c)
    branches = orbit_branches(c)

    window = feature_window(diag, (0.0, 6.0))
    th_all = diag.branch.theta * DEG

    def pb(ax):
        draw_bifurcation(ax, c, diag, (0.0, 6.0), orbits=branches, zoom=(window[0], window[1], 0.0, 90.0))
        ax.legend(fontsize=6, loc="upper right", framealpha=0.9)
        bifurcation_inset(ax, c, diag, [0.05, 0.6, 0.36, 0.3],  # upper left: the no-data band, away from the branch
               (float(np.nanmin(th_all)) - 2, float(np.nanmax(th_all)) + 2, 0.0, 90.0), "the whole branch")

    panels = [Panel("7", "a", f"Kinematic flying squirrel: coefficients from {len(res.trials)} filmed glides, "
                              f"glide-angle bin means +- s.e.m. ({len(bins)} bins) and the spline.", pa,
                    {"bins": [b.as_dict() for b in bins]}),
              Panel("7", "b", "Kinematic flying squirrel: pitch bifurcation diagram with the glide-angle extremes "
                              "of the periodic orbits continued from the Hopf points at " +
                              ", ".join(f"{h.pitch * DEG:.3f}" for h in diag.hopf) + " deg (black: stable, grey: "
                              "unstable).", pb,
                    {"hopf": [h.as_dict() for h in diag.hopf],
                     "orbit_branches": [{"hopf_pitch_deg": br.hopf.pitch * DEG, "end": br.end,
                                         "other_hopf_pitch_deg": (br.other_hopf.pitch * DEG if br.other_hopf
                                                                  else None),
                                         "orbits": [o.as_dict() for o in br.orbits]} for br in branches]})]
    panels.append(_vpd_panel("7", "ci", "kinematic_squirrel", 0.0,
                             data_dir=data_dir, orbits=True))
    panels.append(_vpd_panel("7", "cii", "kinematic_squirrel", 6.0,
                             data_dir=data_dir, orbits=True))
    for letter, n in (("d", 54), ("e", 22)):
        panels.append(_vpd_panel("7", letter, f"squirrel_trial_{n}", 0.0, data_dir=data_dir))
    return PaperFigure("7", "The kinematic flying squirrel", panels, (2, 3))


# --- figure 8 -----------------------------------------------------------------------------------------------
def figure_8(data_dir=None) -> PaperFigure:
    from ..io.datadir import resolve_data_dir
    from ..io.sizes import read_sizes

    rows = [r for r in read_sizes(resolve_data_dir(data_dir)) if r.epsilon and r.mass_g]
    groups: dict[str, list] = {}
    for r in rows:
        groups.setdefault(r.label, []).append(r)
    style = {"Mammalian spp.": ("o", "tab:brown"), "Draco spp.": ("^", "tab:green"), "Snake": ("s", "tab:red"),
             "Fish": ("D", "tab:blue"), "Dragonfly": ("v", "tab:purple"), "Squid": ("P", "tab:orange")}

    def draw(ax):
        for label, rs in sorted(groups.items()):
            m, col = style.get(label, ("x", "black"))
            ax.plot([r.mass_g for r in rs], [r.epsilon for r in rs], m, color=col, mec="black", mew=0.4, ms=6,
                    label=f"{label} ({len(rs)})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("mass (g)")
        ax.set_ylabel("universal glide scaling parameter $\\epsilon = \\rho g c / (2 W_S)$")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, frameon=False)

    nums = {label: [{"mass_g": r.mass_g, "epsilon": r.epsilon, "species": r.latin_name.strip()} for r in rs]
            for label, rs in groups.items()}
    cap = (f"The universal glide scaling parameter epsilon against mass for {len(rows)} gliding animals of "
           "scaling/epsilon.csv, by group: " + ", ".join(f"{k} {len(v)}" for k, v in sorted(groups.items())) + ".")
    return PaperFigure("8", "Universal glide scaling parameter",
                       [Panel("8", "", cap, draw, nums, (6.0, 4.6))], (1, 1))


# --- SI -------------------------------------------------------------------------------------------------------
def figure_s1(data_dir=None) -> PaperFigure:
    p = _vpd_panel("S1", "", "constant", 0.0, "; constant CL = 0.54, CD = 0.29: strong spiralling to a stable "
                                               "focus", data_dir=data_dir)
    return PaperFigure("S1", "Constant coefficients", [p], (1, 1))


def figure_s2(data_dir=None) -> PaperFigure:
    from ..aero.kinematics import analyse
    from ..species import get_species

    sp = get_species("kinematic_squirrel")
    res = analyse(path=sp.data_files(data_dir)[0])
    gam = np.concatenate([k.gamma for k in res.trials]) * DEG
    cl = np.concatenate([k.cl for k in res.trials])
    cd = np.concatenate([k.cd for k in res.trials])
    bins = [b for b in res.bins if b.n > 0]

    def draw(ax):
        ax.plot(gam, cl, ".", ms=2.5, color="tab:blue", alpha=0.4, label="$C_L$ samples")
        ax.plot(gam, cd, ".", ms=2.5, color="tab:red", alpha=0.4, label="$C_D$ samples")
        for i, b in enumerate(bins):
            ax.axvspan(b.lo_deg, b.hi_deg, color="0.86" if i % 2 == 0 else "0.94", zorder=0, lw=0)
        ga = [b.gamma_mean * DEG for b in bins]
        ax.errorbar(ga, [b.cl_mean for b in bins], yerr=[b.cl_sem for b in bins], fmt="o", color="navy", ms=4,
                    capsize=2, label="$C_L$ bin mean $\\pm$ s.e.m.")
        ax.errorbar(ga, [b.cd_mean for b in bins], yerr=[b.cd_sem for b in bins], fmt="s", color="darkred",
                    ms=4, capsize=2, label="$C_D$ bin mean $\\pm$ s.e.m.")
        ax.set_xlabel("glide angle $\\gamma$ (deg)")
        ax.set_ylabel("force coefficient")
        ax.set_ylim(-0.5, 4.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)

    cap = (f"Kinematic data (SI section 4): CL and CD of every sample of the {len(res.trials)} selected trials "
           f"({gam.size} samples) against glide angle, with the glide-angle bins (shaded) and their means +- s.e.m.")
    return PaperFigure("S2", "Kinematic coefficients and their bins",
                       [Panel("S2", "", cap, draw, {"samples": int(gam.size), "bins": [b.as_dict() for b in bins]},
                              (6.2, 4.4))], (1, 1))


def figure_s3(data_dir=None) -> PaperFigure:
    from ..analysis.manifolds import acceleration_along, saddle_manifolds
    from ..species import coefficients_of
    from ..runtime.system import to_polar

    c = coefficients_of("snake", data_dir)
    pitch = math.radians(5.0)
    sm = saddle_manifolds(c, pitch)[0]
    ap = sm.approximation
    curves = []
    for br in sm.unstable:
        x, _ = ap.to_eigen(*to_polar(br.vx, br.vz))
        curves.append((np.asarray(x), br.acceleration))
    xs = np.linspace(-0.3, 0.3, 301)
    a2, a3 = acceleration_along(c, ap, xs, 2), acceleration_along(c, ap, xs, 3)

    def draw(ax):
        for k, (x, acc) in enumerate(curves):
            ax.plot(x, acc, color=MANIFOLD_RED, lw=1.8, label="numerical manifold" if k == 0 else None)
        ax.plot(xs, a2, "--", color="tab:green", lw=1.2, label="2nd-order approximation")
        ax.plot(xs, a3, ":", color="black", lw=1.4, label="3rd-order approximation")
        ax.axhline(0.1, color=PURPLE, lw=0.8, ls="-.", label="0.1 g")
        ax.set_xlim(-0.3, 0.3)
        ax.set_ylim(0, max(0.3, float(np.nanmax(a3)) * 1.1))
        ax.set_xlabel("coordinate along the unstable eigenvector $x$ (rescaled)")
        ax.set_ylabel("acceleration magnitude $|a|$ (units of g)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)

    cap = ("Flying snake, pitch 5 deg: acceleration magnitude along the terminal velocity manifold through the "
           f"saddle at gamma* = {sm.saddle.gamma * DEG:.2f} deg, numerically and on its 2nd- and 3rd-order "
           f"approximations (a = {ap.a:.4g}, b = {ap.b:.4g}, SI 6.4).")
    return PaperFigure("S3", "Acceleration along the terminal velocity manifold",
                       [Panel("S3", "", cap, draw, {"a": ap.a, "b": ap.b}, (6.0, 4.4))], (1, 1))


#: the panels of each figure, as the builders make them
PANELS = {"1": list("abcdefg"), "2": [""], "3": [""], "4": list(LETTERS),
          "5": [letter + r for letter in LETTERS for r in ROMAN], "6": list(LETTERS),
          "7": ["a", "b", "ci", "cii", "d", "e"], "8": [""], "S1": [""], "S2": [""], "S3": [""]}
BUILDERS = {"1": figure_1, "2": figure_2, "3": figure_3, "4": figure_4, "5": figure_5, "6": figure_6,
            "7": figure_7, "8": figure_8, "S1": figure_s1, "S2": figure_s2, "S3": figure_s3}
