"""The smooth functions of (CL and its derivatives, CD and its derivatives, alpha) that the design's rows bound.

Each is written so that complex steps go through it (exact gradients, :func:`glidecore.design.row_values.partials`): glide angle, pitch, tau = CL'/CD + 3 and Delta = (CL/CD)' + (CL/CD)^2 + 1 (the
type of an equilibrium), the real parts of the eigenvalues, the damping ratio, the sensitivity
d gamma*/d theta, smooth maxima and minima for the window conditions on pairs of neighbouring angles, and the
first Lyapunov coefficient (SI eq 6.39, by central differences). ``FUNCS`` names them, ``ORDER`` says the
highest derivative each uses and ``UNITS`` the unit of its rows.
"""

from __future__ import annotations

import math

import numpy as np

from .margins import DEG, M_ALONE_DEG, M_DELTA, M_TAU, M_THETA_DEG, SMAX_K


def _gamma(L, D):
    """atan2(CD, CL) for CD > 0, written so that complex steps go through it: continuous through CL = 0 (90 deg),
    so that a branch ending where CL reaches 0 never looks like a pitch crossing."""
    return 0.5 * math.pi - np.arctan(L[0] / D[0])


def _tau(L, D):
    return L[1] / D[0] + 3.0


def _delta(L, D):
    return L[1] / D[0] - L[0] * D[1] / D[0] ** 2 + (L[0] / D[0]) ** 2 + 1.0


def _ddelta(L, D):
    """d Delta / d alpha."""
    l0, l1, l2 = L[0], L[1], L[2]
    d0, d1, d2 = D[0], D[1], D[2]
    return (l2 / d0 - l1 * d1 / d0 ** 2 - (l1 * d1 + l0 * d2) / d0 ** 2 + 2 * l0 * d1 ** 2 / d0 ** 3
            + 2 * l0 * l1 / d0 ** 2 - 2 * l0 ** 2 * d1 / d0 ** 3)


def _pref(L, D):
    return D[0] / (2.0 * (L[0] ** 2 + D[0] ** 2) ** 0.25)


def _smax(*u):
    """A smooth lower bound of the maximum of the arrays ``u`` (each in units of its scale): log-sum-exp less
    log(n)/k, which never exceeds the true maximum, so ``_smax(...) >= 0`` guarantees that one of the
    conditions holds (it asks log(n)/k more of the one that does)."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.max(np.real(np.stack(u)), axis=0)
    return m + (np.log(sum(np.exp(k * (x - m)) for x in u)) - math.log(len(u))) / k


def _outside_deg(theta_deg, lo, hi):
    """How far (deg) a pitch lies outside [lo, hi] (negative inside), smoothly."""
    k = SMAX_K
    a, b = lo - theta_deg, theta_deg - hi
    m = np.maximum(np.real(a), np.real(b))
    return m + np.log(np.exp(k * (a - m)) + np.exp(k * (b - m))) / k  # an upper bound: refined by M_THETA_DEG


def _smin(*u):
    """A smooth lower bound of the minimum."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.min(np.real(np.stack(u)), axis=0)
    return m - np.log(sum(np.exp(-k * (x - m)) for x in u)) / k


def _smax_upper(*u):
    """A smooth upper bound of the maximum (log-sum-exp)."""
    k = SMAX_K
    u = np.broadcast_arrays(*u)
    m = np.max(np.real(np.stack(u)), axis=0)
    return m + np.log(sum(np.exp(k * (x - m)) for x in u)) / k


def _disjoint(ti, tj, lo, hi):
    """A smooth lower bound of how far (deg) the pitch interval between ti and tj stays outside [lo, hi]."""
    return _smax(lo - _smax_upper(ti, tj), _smin(ti, tj) - hi)


def _theta_deg(L, D, a):
    return (a - _gamma(L, D)) * DEG


def _pair_no_saddle(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when no saddle between two neighbouring angles has a pitch in [lo, hi]: Delta > 0 at both (the
    interval holds no saddle), or the interval's pitches miss the window."""
    ds = p["dscale"]
    both = _smin(_delta(Li, Di), _delta(Lj, Dj)) / ds - M_DELTA / ds
    return _smax(both, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"], p["hi"]) - M_THETA_DEG)


def _unstable(L, D, p):
    return _smax(-_delta(L, D) / p["dscale"] - M_DELTA / p["dscale"], -_tau(L, D) / p["tscale"] - M_TAU / p["tscale"])


def _pair_alone(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when no stable equilibrium between two neighbouring angles has the pitch p: both unstable, or the
    interval's pitches stay M_ALONE_DEG away from it."""
    both = _smin(_unstable(Li, Di, p), _unstable(Lj, Dj, p))
    return _smax(both, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"] - M_ALONE_DEG,
                                 p["hi"] + M_ALONE_DEG))


def _pair_no_hopf(Li, Di, ai, Lj, Dj, aj, p):
    """>= 0 when tau keeps its sign (that of the base there) between two neighbouring angles, or both are
    saddles, or the interval's pitches miss the window."""
    s = p["sign"]
    keep = _smin(s * _tau(Li, Di), s * _tau(Lj, Dj)) / p["tscale"] - M_TAU / p["tscale"]
    saddles = _smin(-_delta(Li, Di), -_delta(Lj, Dj)) / p["dscale"] - M_DELTA / p["dscale"]
    return _smax(keep, saddles, _disjoint(_theta_deg(Li, Di, ai), _theta_deg(Lj, Dj, aj), p["lo"], p["hi"])
                 - M_THETA_DEG)


FUNCS = {
    "pair_no_saddle": _pair_no_saddle,
    "pair_alone": _pair_alone,
    "pair_no_hopf": _pair_no_hopf,
    "theta_deg": lambda L, D, a, p: (a - _gamma(L, D)) * DEG,
    "gamma_deg": lambda L, D, a, p: _gamma(L, D) * DEG,
    "tau": lambda L, D, a, p: _tau(L, D),
    "delta": lambda L, D, a, p: _delta(L, D),
    "ddelta": lambda L, D, a, p: _ddelta(L, D),
    "disc": lambda L, D, a, p: _tau(L, D) ** 2 - 8.0 * _delta(L, D),
    "re_node": lambda L, D, a, p: _pref(L, D) * (-_tau(L, D) + np.sqrt(_tau(L, D) ** 2 - 8.0 * _delta(L, D))),
    "re_focus": lambda L, D, a, p: -_pref(L, D) * _tau(L, D),
    "damping": lambda L, D, a, p: _tau(L, D) / np.sqrt(8.0 * _delta(L, D)),
    "sens": lambda L, D, a, p: _sens(L, D),
}
#: highest derivative of CL, CD each function uses
ORDER = {"pair_no_saddle": 1, "pair_alone": 1, "pair_no_hopf": 1, "theta_deg": 0, "gamma_deg": 0, "tau": 1,
         "delta": 1, "ddelta": 2, "disc": 1, "re_node": 1, "re_focus": 1, "damping": 1, "sens": 1, "lyapunov": 3}
UNITS = {"pair_no_saddle": "", "pair_alone": "", "pair_no_hopf": "", "theta_deg": "deg", "gamma_deg": "deg",
         "tau": "", "delta": "", "ddelta": "1/rad", "disc": "", "re_node": "1/time", "re_focus": "1/time",
         "damping": "", "sens": "", "lyapunov": ""}


def _sens(L, D):
    s = L[0] ** 2 + D[0] ** 2
    g1 = (L[0] * D[1] - D[0] * L[1]) / s
    return g1 / (1.0 - g1)


class _Jet:
    """CL, CD and their derivatives at one angle of attack, with the interface lyapunov_si needs."""

    def __init__(self, L, D):
        self.L, self.D = np.asarray(L, float), np.asarray(D, float)

    def derivatives(self, alpha, order=3, outside="raise"):
        return self.L[:order + 1].copy(), self.D[:order + 1].copy()


def _lyapunov(L, D, a, p):
    from ..analysis.hopf import lyapunov_si

    out = np.empty(np.shape(a))
    for i in range(out.size):
        try:
            out.flat[i] = lyapunov_si(_Jet([x.flat[i] for x in L], [x.flat[i] for x in D]), float(np.ravel(a)[i]))
        except Exception:  # noqa: BLE001  omega^2 <= 0: not a Hopf point; the other rows say why
            out.flat[i] = 0.0
    return out
