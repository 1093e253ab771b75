"""The pitch history's 95 % band and its misfit check (issue 29): the film's noise propagated through the whole
fit of :mod:`glidecore.analysis.pitch_history` by a parametric bootstrap, and what the residuals say about
whether the model can fly the glide at all.

Band (:func:`bootstrap_band`)
-----------------------------
A parametric bootstrap of the film's position noise through the fit, linearised about the chosen fit (the fit's
exact Jacobian of the discrete glide, so each resample costs a few small solves instead of a refit):

1. The bootstrap's truth is a *less smoothed* fit, the candidate of roughness weight ``lam / 10`` (or the most
   flexible one tried): its difference from the chosen fit carries the detail that smoothing removes, so that the
   resamples see the smoothing bias as well as the noise.
2. Each resample adds Gaussian position noise (the film's per-sample sigma_x, sigma_z, scaled by sqrt(kappa^2)
   when the residual exceeds the noise, and by :func:`noise_level_margin` for the uncertainty of sigma's own
   estimate), whitened like the data; when the residual is structured, draws of its own covariance
   (:class:`Discrepancy`: the model-discrepancy term) instead.
3. For every roughness weight tried, one Gauss-Newton step from the chosen fit with that weight's normal matrix
   J^T J + lam R (J: whitened velocity rows; R: the roughness Gram matrix); Mallows' Cp of the linearised fits
   chooses the weight again (the roughness choice is inside the bootstrap, not fixed).
4. The band's half-width at each sample is the 95th percentile of |theta* - theta_truth| over the resamples
   (variance, bias and the roughness choice together), with the spline's own representation error
   (:func:`representation_error`) added in quadrature; ``sd`` is that half-width / 1.96.

Misfit (:class:`FitCheck`)
--------------------------
The fit is called *unreliable* when the model cannot reproduce the glide within the film's noise: the most
flexible fit's residual is more than :data:`KAPPA2_LIMIT` times the noise's (kappa^2, a residual sum of squares
against its expectation under noise), or the chosen fit's residual lies beyond the 99.9th percentile of its
bootstrap distribution under the noise by more than that factor, or the film's (CL, CD) lie a median of more
than :data:`DISTANCE_LIMIT` standard deviations from those of the fitted glide, measured alike
(:func:`coefficient_distance`; the fitted glide's lie on the curves). One line
says which, with the numbers and the likely cause.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the roughness choice's tolerance (glidecore.analysis.pitch_history.CP_TOLERANCE, repeated to keep this module
#: free of the fit's): the largest weight whose criterion lies within it of the smallest
CP_TOLERANCE = 2.0
#: resamples of the band's bootstrap (its RMS deviation converges as 1/sqrt(2 n): 3 % at 500)
RESAMPLES = 500
#: the band's level and the normal quantile that turns its half-width into a standard deviation
BAND_LEVEL, BAND_Z = 0.95, 1.959963984540054
#: the bootstrap's truth: the candidate fit with this fraction of the chosen roughness weight (or the nearest above)
PILOT_FRACTION = 0.1
#: kappa^2 above which the residual is no longer the film's noise (the residual's RMS twice the noise's)
KAPPA2_LIMIT = 4.0
#: median Mahalanobis distance of the film's (CL, CD) to the fitted glide's (in standard deviations of the
#: measurement; 0.65-1.04 in the coverage study when the model flies the glide, 39-320 under curve mismatch)
#: above which the curves are off the glide's coefficients
DISTANCE_LIMIT = 3.0


@dataclass(frozen=True)
class Discrepancy:
    """The whitened residuals' covariance when they are more than the film's noise: per component (x, z rows),
    Sigma = a I + b R_phi, white noise of variance a and a structured part of variance b with the correlation
    phi^|i - j| of an AR(1) process (the model-discrepancy term). ``b = 0``: the residual is white (then
    ``a`` is kappa^2 of that component, at least 1: never less noise than the film's estimate)."""

    a: tuple
    b: tuple
    phi: tuple
    n: int

    @property
    def structured(self) -> bool:
        return any(v > 0 for v in self.b)

    def _blocks(self):
        return ((slice(0, self.n), 0), (slice(self.n, 2 * self.n), 1))

    @staticmethod
    def _filter(phi, y, transpose=False):
        """L y (or L^T y) for the AR(1) generator L of R_phi = L L^T (columns of ``y``)."""
        from scipy.signal import lfilter

        b, a = [math.sqrt(1.0 - phi * phi)], [1.0, -phi]
        y = np.array(y, float, copy=True)
        if not transpose:
            y[0] /= math.sqrt(1.0 - phi * phi)
            return lfilter(b, a, y, axis=0)
        out = lfilter(b, a, y[::-1], axis=0)[::-1]
        out[0] /= math.sqrt(1.0 - phi * phi)
        return out

    def project(self, J) -> np.ndarray:
        """J^T Sigma J."""
        M = np.zeros((J.shape[1], J.shape[1]))
        for blk, i in self._blocks():
            Jb = J[blk]
            M += self.a[i] * (Jb.T @ Jb)
            if self.b[i] > 0:
                G = self._filter(self.phi[i], Jb, transpose=True)
                M += self.b[i] * (G.T @ G)
        return M

    def trace(self) -> float:
        return float(self.n * (sum(self.a) + sum(self.b)))

    def unit(self) -> tuple:
        """Per component, the residual sum of squares worth one independent sample: the variance a + b times
        the integrated correlation time (a + b (1 + phi) / (1 - phi)) / (a + b) of white noise plus AR(1)."""
        return tuple(a + b * (1.0 + f) / (1.0 - f) for a, b, f in zip(self.a, self.b, self.phi))

    def criterion(self, res) -> np.ndarray:
        """sum over the components of RSS / :meth:`unit` (``res``: residual rows, 2n x ...): the residual sum of
        squares in units of independent samples, the first term of :func:`structured_cp`."""
        u = self.unit()
        n = self.n
        return (np.sum(res[:n] ** 2, axis=0) / u[0] + np.sum(res[n:] ** 2, axis=0) / u[1])

    def sample(self, rng, resamples: int) -> np.ndarray:
        """Draws of the whitened residual noise (2n x resamples)."""
        out = np.empty((2 * self.n, resamples))
        for blk, i in self._blocks():
            e = math.sqrt(self.a[i]) * rng.standard_normal((self.n, resamples))
            if self.b[i] > 0:
                e += math.sqrt(self.b[i]) * self._filter(self.phi[i], rng.standard_normal((self.n, resamples)))
            out[blk] = e
        return out

    def as_dict(self) -> dict:
        return {"white_variance": list(self.a), "structured_variance": list(self.b), "correlation_phi": list(self.phi),
                "correlation_time_samples": [(1 + f) / (1 - f) if b > 0 else 1.0 for f, b in zip(self.phi, self.b)],
                "definition": "whitened residual covariance a I + b phi^|i-j| per component (x, z), estimated from "
                              "the most flexible fit's residuals (autocovariances at lags 0-2; b = 0 unless the "
                              "lag-1 autocorrelation is significant at 3 sd); a + b >= 1"}


def structured_cp(disc: Discrepancy, res, df) -> np.ndarray:
    """The roughness criterion when the residual is structured: sum RSS_i / unit_i + 2 df, an AIC whose residuals
    count as the independent samples they are worth (:meth:`Discrepancy.unit`), df = tr(A) the fit's degrees of
    freedom. A misfit correlated over many samples is worth few: a pitch that follows it pays 2 per degree of
    freedom but gains little, so the choice does not chase a misfit into oscillation (issue 29)."""
    return disc.criterion(res) + 2.0 * np.asarray(df, float)


def discrepancy(residual, n: int) -> Discrepancy:
    """Estimate :class:`Discrepancy` from the whitened residual (x rows then z rows) of the most flexible fit:
    autocovariances c0, c1, c2; phi = c2 / c1, b = c1 / phi when the lag-1 autocorrelation c1 / c0 exceeds
    3 / sqrt(n) (white noise: 0 within 1 / sqrt(n)); a = c0 - b; a + b scaled up to 1 when less."""
    a, b, phi = [], [], []
    for blk in (slice(0, n), slice(n, 2 * n)):
        r = np.asarray(residual[blk], float)
        c0 = float(r @ r) / n
        c1 = float(r[1:] @ r[:-1]) / n
        c2 = float(r[2:] @ r[:-2]) / n
        bb, ff = 0.0, 0.0
        if c0 > 0 and c1 / c0 > 3.0 / math.sqrt(n) and c2 > 0:
            ff = min(max(c2 / c1, 0.0), 0.999)
            if ff > 0:
                bb = min(c1 / ff, c0)
        aa = c0 - bb
        tot = aa + bb
        if tot < 1.0:  # never less than the film's own noise
            aa, bb = (1.0 - bb, bb) if bb < 1.0 else (0.0, bb)
            if aa + bb < 1.0:
                aa = 1.0 - bb
        a.append(max(aa, 0.0))
        b.append(bb)
        phi.append(ff)
    return Discrepancy(tuple(a), tuple(b), tuple(phi), n)


def noise_level_margin(n: int, order: int = 4) -> float:
    """The factor on the film's estimated noise sigma that makes the resamples' noise the upper ~97.5 % bound of
    what the data allow: sigma is estimated from order-``order`` differences of ``n`` samples, whose squares have
    a relative variance of 2 sum(rho_k^2) / n (rho the differences' autocorrelation: 1, -0.8, 0.4, -0.114, 0.014
    for order 4), so sigma's relative standard deviation is half its square root; 1 + 2 of those."""
    from math import comb

    c = [(-1) ** k * comb(2 * order, order + k) / comb(2 * order, order) for k in range(order + 1)]
    s2 = 1.0 + 2.0 * sum(x * x for x in c[1:])
    return 1.0 + 2.0 * 0.5 * math.sqrt(2.0 * s2 / max(n, 1))


@dataclass
class BootstrapBand:
    """The band's bootstrap: ``sd`` (rad, per sample) the 95th percentile of the resampled pitch's distance from
    the bootstrap's truth, divided by 1.96; ``lams`` the roughness weight each resample chose; ``rss_null`` the
    chosen fit's whitened
    residual sum of squares in every resample (its distribution under the film's noise); ``noise_rss`` the noise's
    own sum of squares (no fit) per resample; ``pilot_lam`` the bootstrap truth's roughness weight."""

    sd: np.ndarray
    lams: np.ndarray
    rss_null: np.ndarray
    noise_rss: np.ndarray
    pilot_lam: float
    resamples: int
    scale: float

    def as_dict(self) -> dict:
        vals, counts = np.unique(self.lams, return_counts=True)
        return {"resamples": self.resamples, "pilot_roughness_weight": self.pilot_lam,
                "noise_scale": self.scale,
                "roughness_weights_chosen": {f"{v:g}": int(c) for v, c in zip(vals, counts)},
                "method": "parametric bootstrap of the film's position noise (scaled by sqrt(kappa2)) through the "
                          "moving window, the whitening, Mallows' Cp over the roughness weights and the "
                          "least-squares fit (linearised at the chosen fit), about a truth smoothed 10 times "
                          "less; band = theta +- the 95th percentile of |theta* - truth| at each sample, "
                          "with the spline's "
                          "interpolation error (5/384) h^4 |d4 theta/dt4| added in quadrature"}


def bootstrap_band(prob, cands, chosen: int, kappa2: float, spline, resamples: int = RESAMPLES,
                   seed: int = 0, discrepancy: Discrepancy | None = None) -> BootstrapBand:
    """The parametric bootstrap of the module docstring for the fit ``cands[chosen]`` of ``prob``
    (a :class:`glidecore.analysis.pitch_history.problem._Problem`), ``cands`` every roughness weight tried."""
    best = cands[chosen]
    fit = best.fit
    lam0 = best.lam
    pilot = min((c for c in cands if c.lam >= lam0 * PILOT_FRACTION * (1 - 1e-9)), key=lambda c: c.lam)
    n_c = spline.coefficients.size
    Jv = fit.J_v                                     # whitened velocity rows (2n x P)
    P = Jv.shape[1]
    L = prob.roughness_rows(spline)
    R = np.zeros((P, P))
    R[:n_c, :n_c] = L.T @ L
    p_hat = np.concatenate([fit.c, prob.launch_parameters(fit.launch)])
    JtJ = Jv.T @ Jv
    _, M = prob.noise_products(Jv)                   # J^T Sigma_w J: the noise's covariance projected
    N = Jv.shape[0]
    lams = np.array([c.lam for c in cands], float)
    Hinv, trAS, trASA = [], [], []
    for lam in lams:
        Hi = np.linalg.pinv(JtJ + lam * R, rcond=1e-13, hermitian=True)
        Hinv.append(Hi)
        trAS.append(float(np.trace(Hi @ M)))
        trASA.append(float(np.trace(Hi @ M @ Hi @ JtJ)))
    Hinv = np.array(Hinv)
    trAS, trASA = np.array(trAS), np.array(trASA)
    # residual of the chosen fit against the bootstrap truth's glide (model minus truth, whitened)
    rho_truth = prob.w * (fit.r_v - pilot.fit.r_v)
    n = prob.tau.size
    scale = math.sqrt(max(kappa2, 1.0)) * noise_level_margin(n)
    rng = np.random.default_rng(seed)
    ex = rng.standard_normal((n, resamples)) * prob.kin.sigma_x[:, None]
    ez = rng.standard_normal((n, resamples)) * prob.kin.sigma_z[:, None]
    E0 = prob.w[:, None] * prob.noise_rows(ex, ez)    # the film's noise alone, whitened
    structured = discrepancy is not None and discrepancy.structured
    E = discrepancy.sample(rng, resamples) if structured else scale * E0
    rho = rho_truth[:, None] - E                      # residual of p_hat against each resample's data
    g = Jv.T @ rho                                    # gradient of the data term at p_hat (P x B)
    Rp = R @ p_hat
    # one Gauss-Newton step per roughness weight: dp = -H^-1 (J^T rho + lam R p_hat)
    dP = -np.einsum("kij,kjb->kib", Hinv, g[None, :, :] + lams[:, None, None] * Rp[None, :, None])
    res = rho[None, :, :] + np.einsum("ij,kjb->kib", Jv, dP)
    rss = np.einsum("kib,kib->kb", res, res)          # (K, B)
    flex = int(np.argmin(lams))
    expected_flex = N - 2.0 * trAS[flex] + trASA[flex]
    if structured:  # the fit's rule: the structured criterion
        df = np.array([float(np.trace(Hi @ JtJ)) for Hi in Hinv])
        cp = np.stack([structured_cp(discrepancy, res[k], df[k]) for k in range(lams.size)])
        tol = np.full(resamples, CP_TOLERANCE)
    else:
        k2 = np.maximum(1.0, rss[flex] / max(expected_flex, 1e-12))  # each resample's own kappa^2, as in the fit
        cp = rss - k2[None, :] * N + 2.0 * k2[None, :] * trAS[:, None]
        tol = CP_TOLERANCE * k2
    # the fit's rule: the largest weight within the tolerance of the smallest criterion
    within = cp <= cp.min(axis=0)[None, :] + tol[None, :]
    order = np.argsort(-lams)                         # largest weight first
    pick = order[np.argmax(within[order], axis=0)]   # (B,)
    dp = dP[pick, :, np.arange(resamples)]           # (B, P)
    B = spline.basis(prob.tau)
    dev = (fit.c[None, :] + dp[:, :n_c] - pilot.fit.c[None, :]) @ B.T   # theta* - truth (B x n)
    # the band's half-width: the 95th percentile of |theta* - truth| at each sample (as a standard deviation:
    # divided by 1.96, so that the band theta +- 1.96 sd is that percentile)
    half = np.quantile(np.abs(dev), BAND_LEVEL, axis=0)
    # and the spline's own error, beyond every fit in its span (added in quadrature)
    rep = representation_error(spline.knots, fit.c, spline.degree, prob.tau)
    sd = np.sqrt(half ** 2 + rep ** 2) / BAND_Z
    # the chosen weight's residual under pure noise (truth = the chosen fit itself): the null of the misfit test
    rho0 = -E0
    dP0 = -Hinv[chosen] @ (Jv.T @ rho0 + lam0 * Rp[:, None])
    r0 = rho0 + Jv @ dP0
    rss0 = np.einsum("ib,ib->b", r0, r0)
    return BootstrapBand(sd, lams[pick], rss0, np.einsum("ib,ib->b", rho0, rho0), float(pilot.lam), int(resamples),
                         scale)


def representation_error(knots, coefficients, degree: int, tau) -> np.ndarray:
    """The spline's own error (rad) at times ``tau``: the cubic-spline interpolation bound (5/384) h^4 |f4|
    (h the knot spacing, f4 the fourth derivative of the pitch), f4 estimated from the fitted cubic's jumps of
    its third derivative at the knots on either side of each sample, divided by h. What no fit in the spline's
    span can remove, and so what no bootstrap in it sees: a pitch that changes as fast as the knots allow (a 2 Hz
    sine at 8 knots per second) needs it."""
    from scipy.interpolate import BSpline

    if degree != 3:
        return np.zeros(np.shape(tau))
    br = np.unique(knots)
    if br.size < 3:
        return np.zeros(np.shape(tau))
    d3 = BSpline(knots, coefficients, degree).derivative(3)(0.5 * (br[1:] + br[:-1]))  # constant per interval
    h = np.diff(br)
    jump = np.abs(np.diff(d3))                                  # at the inner knots
    f4 = np.concatenate([[0.0], jump, [0.0]])                   # per break point
    f4_int = np.maximum(f4[:-1], f4[1:]) / h                    # per interval: the larger of its two ends
    i = np.clip(np.searchsorted(br, tau, side="right") - 1, 0, h.size - 1)
    return 5.0 / 384.0 * h[i] ** 4 * f4_int[i]


@dataclass
class FitCheck:
    """Can the model fly this glide? The numbers behind the one-line verdict (:meth:`line`).

    Attributes
    ----------
    kappa2 : float
        The most flexible fit's whitened residual sum of squares over its expectation under the film's noise
        (1: the noise; 1222: the curves cannot fly the glide).
    residual_ratio : float
        The chosen fit's residual sum of squares over the 99.9th percentile of its bootstrap distribution under the
        film's noise (> 1: beyond the noise).
    distance_sd : float
        Median Mahalanobis distance (in the measurement's standard deviations) of the film's (CL, CD) from the
        fitted glide's, measured alike (:func:`coefficient_distance`; 0.65-1.04 on the study's glides that the
        model flies).
    at_edge_fraction : float
        Fraction of the samples whose nearest point is an end of the data range.
    reliable : bool
    cause : str
        The likely cause when unreliable ('' otherwise).
    """

    kappa2: float
    residual_ratio: float
    distance_sd: float
    at_edge_fraction: float
    reliable: bool
    cause: str

    def line(self) -> str:
        nums = (f"kappa^2 = {self.kappa2:.3g}, residual {self.residual_ratio:.3g} x the noise's 99.9th percentile, "
                f"(CL, CD) a median {self.distance_sd:.3g} sd off the fitted glide's")
        if self.reliable:
            return f"fit consistent with the film's noise ({nums})"
        return f"fit UNRELIABLE: {self.cause} ({nums}); the band may not cover the true pitch"

    def as_dict(self) -> dict:
        return {"reliable": self.reliable, "kappa2": self.kappa2, "residual_ratio": self.residual_ratio,
                "pointwise_median_distance_sd": self.distance_sd, "at_edge_fraction": self.at_edge_fraction,
                "cause": self.cause, "line": self.line(),
                "definition": f"unreliable when kappa^2 > {KAPPA2_LIMIT:g} (the most flexible fit's residual sum of "
                              "squares over its expectation under the film's noise), or the chosen fit's residual "
                              f"exceeds {KAPPA2_LIMIT:g} times the 99.9th percentile of its bootstrap distribution "
                              "under the noise, or the film's (CL, CD) lie a median of more than "
                              f"{DISTANCE_LIMIT:g} measurement sd from the fitted glide's (on the curves), both "
                              "measured by the same moving windows"}


def coefficient_distance(kin, model_kin) -> np.ndarray:
    """Per sample, the Mahalanobis distance (in the measurement's standard deviations, the covariance of
    ``kin.cov``) between the film's (CL, CD) and those of the fitted model glide measured alike (the same moving
    windows and force balance on its positions): at most about chi with 2 degrees of freedom (median 1.18; less,
    0.65-1.04, on the study's glides) when the model flies the glide; large when the fitted glide's coefficients,
    which lie on the curves, are off the film's."""
    e = np.stack([kin.cl - model_kin.cl, kin.cd - model_kin.cd], axis=1)
    inv = np.linalg.inv(kin.cov + np.eye(2) * 1e-18)
    return np.sqrt(np.maximum(np.einsum("ni,nij,nj->n", e, inv, e), 0.0))


def fit_check(kappa2: float, rss: float, band: BootstrapBand, distance, at_edge) -> FitCheck:
    """The :class:`FitCheck` of a fit: ``rss`` its whitened residual sum of squares, ``band`` its bootstrap,
    ``distance`` :func:`coefficient_distance` per sample, ``at_edge`` step 1's samples nearest an end of the data
    range."""
    q = float(np.quantile(band.rss_null, 0.999))
    ratio = rss / q if q > 0 else float("inf")
    dist = float(np.median(distance))
    edge = float(np.mean(at_edge))
    causes = []
    if dist > DISTANCE_LIMIT:
        causes.append("the film's CL, CD lie off the curves where the fitted glide flies: the curves do not match "
                      "this glider (another fit of the coefficients, or other data)")
    if edge > 0.25:
        causes.append(f"{100 * edge:.0f} % of the samples need coefficients beyond the curves' data range")
    misfit = kappa2 > KAPPA2_LIMIT or ratio > KAPPA2_LIMIT
    if misfit and not causes:
        causes.append("the glide needs more than a pitch history within the curves: the curves are off, or the "
                      "pitch changes faster than the spline's knots resolve, or the film's errors are not white noise")
    reliable = not (misfit or dist > DISTANCE_LIMIT)
    return FitCheck(float(kappa2), float(ratio), dist, edge, reliable, "; ".join(causes) if not reliable else "")
