"""The limits of a design (change of CL and CD, CD >= cd_min, CL/CD <= max_ld, slopes, curvatures) as linear
rows of its problem on a grid, with the coefficients' search box and the inner box."""

from __future__ import annotations

import numpy as np

from .grids import _grid, _unique
from .margins import LIMIT_MARGIN, SEARCH_BOX


def add_limits(P) -> None:
    """The limits, as linear rows on a grid of ``step_deg`` (at most 0.5 deg for the change and CD) with the
    targets' angles of attack and the refinement's angles added: |Delta CL(alpha)| and |Delta CD(alpha)| at
    most (1 - LIMIT_MARGIN) times the limit there, CD >= cd_min (1 + LIMIT_MARGIN), CL/CD <= max_ld, slopes
    and curvatures. The coefficients also get a box (SEARCH_BOX times the largest limit over each basis
    function's support) that only keeps the search finite: the curve limits themselves are the rows, so the
    limits are met with all they allow, not with a sufficient condition on the coefficients (that, with a
    relative limit, allowed only a fraction of it). Between the grid points the verification checks them, and
    the refinement adds the angles it finds."""
    lim = P.spec.limits
    n = P.n
    lo = np.full(2 * n, -np.inf)
    hi = np.full(2 * n, np.inf)
    groups = ["search box (coefficients)"] * (2 * n)
    fine = np.linspace(P.lo, P.hi, 2001)
    Bf = P.basis.matrix(fine) > 1e-12
    L0f, D0f = P.base.clcd(fine)
    floor_l = 0.1 * float(np.max(np.abs(L0f)))

    def cl_limit(L0):
        if "cl_change" in lim:
            return np.full(np.shape(L0), lim["cl_change"]), "limit cl_change"
        if "cl_change_relative" in lim:
            return lim["cl_change_relative"] * np.maximum(np.abs(L0), floor_l), "limit cl_change_relative"
        return None, None

    def cd_limit(D0):
        if "cd_change" in lim:
            return np.full(np.shape(D0), lim["cd_change"]), "limit cd_change"
        if "cd_change_relative" in lim:
            return lim["cd_change_relative"] * np.asarray(D0), "limit cd_change_relative"
        return None, None

    el, _ = cl_limit(L0f)
    ed, _ = cd_limit(D0f)
    for j in range(n):
        on = Bf[:, j]
        if el is not None:
            e = SEARCH_BOX * float(np.max(el[on]))
            lo[j], hi[j] = -e, e
        if ed is not None:
            e = SEARCH_BOX * float(np.max(ed[on]))
            lo[n + j], hi[n + j] = -e, e
    P.coef_bounds = (lo, hi, groups)
    # the inner box: the basis functions are >= 0 and sum to 1, so |c_j| <= the smallest limit on the support
    # of B_j (and d_j >= cd_min - the smallest base CD there) keeps the curves within the limits at every
    # angle. A sufficient condition, and with a relative limit only a fraction of it: the solver's first
    # phase, whose solution (when it has one) is feasible for the rows and the second phase improves on it
    ilo, ihi = np.full(2 * n, -np.inf), np.full(2 * n, np.inf)
    for j in range(n):
        on = Bf[:, j]
        if el is not None:
            e = float(np.min(el[on]))
            ilo[j], ihi[j] = -e, e
        e = float(np.min(ed[on])) if ed is not None else np.inf
        cmin = lim.get("cd_min", 0.5 * float(np.min(D0f)))
        floor = cmin - float(np.min(D0f[on]))
        ilo[n + j], ihi[n + j] = max(-e, floor), e
    P.inner_bounds = (ilo, ihi, groups)
    cd_min = lim.get("cd_min", 0.5 * float(np.min(D0f)))
    P.limit_text = {"limit cl_change": f"|Delta CL| <= {lim.get('cl_change', 0):g}",
                    "limit cl_change_relative": f"|Delta CL| <= {lim.get('cl_change_relative', 0):g} |CL| "
                                                "(10 % floor)",
                    "limit cd_change": f"|Delta CD| <= {lim.get('cd_change', 0):g}",
                    "limit cd_change_relative": f"|Delta CD| <= {lim.get('cd_change_relative', 0):g} CD",
                    "limit cd_min": f"CD >= {cd_min:.4g}",
                    "search box (coefficients)": f"|coefficient| <= {SEARCH_BOX:g} x the largest change allowed "
                                                 "on its support"}
    keys = [a for a in P.key_alphas if P.lo <= a <= P.hi]
    grid = _unique(np.r_[_grid(P, lim["step_deg"]), keys], 1e-9)
    cgrid = _unique(np.r_[_grid(P, min(lim["step_deg"], 0.5)), keys], 1e-9)
    Mlc, blc = P.curve_rows(cgrid, "cl")
    Mdc, bdc = P.curve_rows(cgrid, "cd")
    e, g = cl_limit(blc)
    if e is not None:  # |CL - CL0| <= e (1 - margin): two rows, in CL
        P.add_linear(g, P.limit_text[g], "ineq", np.vstack([-Mlc, Mlc]), np.r_[e, e] * (1 - LIMIT_MARGIN), "CL",
                     np.r_[cgrid, cgrid], relax=np.r_[e, e] * LIMIT_MARGIN)
    e, g = cd_limit(bdc)
    if e is not None:
        P.add_linear(g, P.limit_text[g], "ineq", np.vstack([-Mdc, Mdc]), np.r_[e, e] * (1 - LIMIT_MARGIN), "CD",
                     np.r_[cgrid, cgrid], relax=np.r_[e, e] * LIMIT_MARGIN)
    P.add_linear("limit cd_min", P.limit_text["limit cd_min"], "ineq", Mdc, bdc - cd_min * (1 + LIMIT_MARGIN), "CD",
                 cgrid, relax=np.full(cgrid.size, cd_min * LIMIT_MARGIN))
    Ml, bl = P.curve_rows(grid, "cl")
    Md, bd = P.curve_rows(grid, "cd")
    if "max_ld" in lim:
        m = lim["max_ld"]
        w = 1.0 / np.maximum(bd, 1e-6)  # (m CD - CL) / CD0: about m - CL/CD, in units of L/D
        P.add_linear("limit max_ld", f"CL/CD <= {m:g}", "ineq", -(Ml - m * Md) * w[:, None], -(bl - m * bd) * w, "L/D",
                     grid)
    for key, which, nu, unit in (("cl_slope", "cl", 1, "1/rad"), ("cd_slope", "cd", 1, "1/rad")):
        if key in lim:
            M, b = P.curve_rows(grid, which, nu)
            s0, s1 = lim[key]
            P.add_linear(f"limit {key}", f"{s0:g} <= d{which.upper()}/d alpha <= {s1:g}", "ineq",
                         np.vstack([M, -M]), np.r_[b - s0, s1 - b], unit, np.r_[grid, grid])
    for key, which in (("cl_curvature", "cl"), ("cd_curvature", "cd")):
        if key in lim:
            M, b = P.curve_rows(grid, which, 2)
            k = lim[key]
            P.add_linear(f"limit {key}", f"|d2{which.upper()}/d alpha2| <= {k:g}", "ineq", np.vstack([M, -M]),
                         np.r_[k - b, k + b], "1/rad2", np.r_[grid, grid])
