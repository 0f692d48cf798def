r"""A deployed sensor's prediction interval, with or without its trial number, and the
check of a calibration on held-out trials (``stretchcap calibrate --validate-trials K``).

**The trials' offsets.** The calibration's K trials each shift ln C about the curve by an
offset; their means x_j (j = 1 … K) are modelled as a line, a random walk and white noise,

.. math:: x_j = a + b\,j + W_j + u_j + \bar e_j, \qquad W_j - W_{j-1} \sim N(0, q),
          \qquad u_j \sim N(0, \tau_u^2), \qquad \bar e_j \sim N(0, \sigma_w^2/n_j)   (D1)

the local level model with a drift (random walk plus noise: A. C. Harvey, *Forecasting,
Structural Time Series Models and the Kalman Filter*, Cambridge University Press (1989),
ch. 2, doi:10.1017/CBO9781107049994), with a line b that is the drift of a straight trend
and a walk W that is drift that is not one (steps, wander). A trial's own offset u_j and its
readings' mean scatter make the white part, of variance w = τ_u² + σ_w² mean(1/n_j).
q = 0 is the straight line with white trial offsets; w = its floor σ_w² mean(1/n_j), a pure
walk.

**Estimating (w, q)** from the calibration's trials only (:func:`estimate_walk`): by
restricted maximum likelihood (REML: the likelihood of the K − 2 contrasts of the trial
means free of the line, H. D. Patterson and R. Thompson, Biometrika 58, 545 (1971),
doi:10.1093/biomet/58.3.545). Orthonormal contrasts T that diagonalise the walk's
covariance, TᵀCT = diag μ_i, make the contrasts z = Tᵀx independent, z_i ~ N(0, w (1 +
λ μ_i)) with λ = q/w; w is profiled out (ŵ(λ) = mean z_i²/(1 + λ μ_i), held at its floor)
and λ maximised over a grid (:data:`WALK_RATIOS`). REML replaced the moments (residual
mean square and mean square successive difference equated to their expectations) that
schema 5 first wrote: at q = 0 both give q̂ = 0 in 55–60 % of 10-trial series, but
the moments' q̂ is 0 in about a quarter of strong walks too and REML's only where the walk
looks white (Monte Carlo, tests/test_deployment.py).

**A reading at trial n.** The trial's offset is forecast by the best linear unbiased
predictor under Eq D1 (:func:`walk_forecast`: generalised least squares for the line,
plus the walk's part of the last trials' departure from it; the Kalman filter's forecast
of the same model), δ_n. Its error variance, less the white part of the mean level w/K
that the curve's own band holds,

.. math:: V_n = \mathrm{Var}(\ell_n - \hat\ell_n) - w/K                           (D2)

grows with the trials since the calibration: linearly for the walk, quadratically for the
slope. With q = 0 it is the least-squares line through the trial means, δ_n = b̂ (n − N̄)
(the curve holds their mean level) and V_n = w (n − N̄)²/S_xx. About its trial's level a
reading scatters by σ_w² + τ_u². A reading's ln c − ln C(ε) is then
N(δ_n, σ_w² + τ_u² + V_n + s_c²(ε)) (s_c² the curve's own variance).

**Without a trial number**, a sensor recalibrated every N trials is read at one of the
trials K + 1 … K + N: ln c − ln C(ε) is the equal mixture over those n of these normals, and
the prediction interval holds its quantiles (:func:`mixture_bounds`) at probabilities
calibrated by the parametric bootstrap (:func:`calibrated_levels`).

**With a trial number** the reading is that one normal at its n, at its own calibrated
probabilities.

**Calibrated probabilities** (R. Beran, J. Am. Stat. Assoc. 85, 715 (1990),
doi:10.1080/01621459.1990.10474932, "Calibrating prediction regions"; prepivoting,
Biometrika 74, 457 (1987), doi:10.1093/biomet/74.3.457): the plug-in distribution above
ignores that (w, q) are estimated from K − 2 contrasts. :data:`BOOTSTRAP_SERIES` series of
K trial means are drawn from the fitted Eq D1 (its line 0: the forecast is equivariant
under a line), each refitted by REML and forecast; readings at the forecast trials are
drawn from their distribution given the series under the fitted (w, q) (simple kriging of
the walk, plus σ_w² + τ_u²), and each reading's value of its series' plug-in distribution
function (its probability integral transform) is recorded. Their (1 ∓ level)/2 quantiles
are the probabilities at which the real plug-in distribution's quantiles give the
interval: where the plug-in covers less than ``level`` in the fitted model they lie
further out, where it covers more, further in. σ_w² is taken as known (its N − K degrees
of freedom are many times the trials' K − 2); the curve's band is added to the real
interval, not drawn. The seed is fixed: a model reads the same bounds every time.

**What 10 trials can carry** (the Monte-Carlo gate, tests/test_deployment.py: 200
simulated deployments calibrated on 10 trials of 8 readings, white trial offsets of
0.15 %, scatter 0.25 % within a trial; coverage of the 95 % interval without / with the
trial number): a straight drift without a walk (−0.05, −0.15 and 0 % per trial) 96.5–96.7 /
96.4–97.4 %, with no trial
offsets 95.0 / 95.1 %, recalibrated every 5 trials 96.4 / 96.5 %, walks of 0.05 and
0.1 % per trial 95.4 / 94.9 % and 93.7 / 92.2 %: inside the gate's 93–97 % (≥ 90 % with
the number). The moments with Satterthwaite's t gave 97.4–97.6 % without a walk. The
calibration holds the coverage at ``level`` in the fitted model, not in every model 10
trials cannot tell apart from it: a strong walk whose 10 trials look white (REML's
q̂ = 0, 38 % of them at a step of 0.2 % per trial) gets the interval of white offsets,
calibrated where there is no walk, and covers 78 % of its readings; the walk of 0.2 %
per trial gives 90.3 / 88.7 % and that of 0.1 % without trial offsets 91.4 / 89.9 %, under
the gate (the moments gave 90.8 and 91.5 %). The goal is not met there. Widening the
intervals of the series with q̂ = 0 enough to lift them to 93 % would over-cover the
series without a walk, which give q̂ = 0 more often (55 %); nothing is tuned to either
side.

A model file before schema 5 has no ``random_walk``: its offsets are white about the line,
V_n = (n − N̄)² s_b² and the white part τ₀² = τ² − (b̂² − s_b²) K (K + 1)/12, the ANOVA's
between-trial variance τ² less the line's own spread over K equally spaced trials.

Split-conformal intervals would need at least 19 exchangeable groups at 95 %; 10 drifting
trials are neither, hence this model-based route.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from statistics import NormalDist
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap.errors import StretchcapError

if TYPE_CHECKING:
    from stretchcap.calibration.model import CalibratedModel


def _walk_cov(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cov(W_s, W_t) of a random walk with unit variance per trial, W_1 = 0 (two-sided: a
    trial before the first walks back from it); s, t trial numbers, real."""
    ds, dt = np.asarray(s, float)[:, None] - 1.0, np.asarray(t, float)[None, :] - 1.0
    return np.where(ds * dt > 0, np.minimum(np.abs(ds), np.abs(dt)), 0.0)


def estimate_walk(means: Any, floor: float) -> dict[str, Any]:
    r"""(w, q) of Eq D1 from K ≥ 4 trial means (module docstring), each ≥ 0.

    Parameters
    ----------
    means : array_like
        The trials' mean offsets of ln C about the curve [-], in the order they were taken.
    floor : float
        σ_w² mean(1/n_j), the white variance the readings' own scatter gives a trial's mean
        [-]: the least w can be.

    Returns
    -------
    dict
        ``increment_variance`` q, ``mean_variance`` w and ``offset_variance``
        τ_u² = w − ``floor`` [-] (ln C squared), and ``offsets``, the means as given (the
        forecast's data, :func:`walk_forecast`).
    """
    x = np.asarray(means, float).ravel()
    if x.size < 4:
        raise StretchcapError(f"estimate_walk: needs 4 or more trial means (got {x.size})")
    w, q = _estimate_batch(x[None, :], np.array([float(floor)]))
    return {
        "increment_variance": float(q[0]),
        "mean_variance": float(w[0]),
        "offset_variance": float(w[0] - floor),
        "offsets": [float(v) for v in x],
    }


WALK_RATIOS = np.concatenate([[0.0], np.logspace(-4, 4, 321)])
"""The grid of λ = q/w over which :func:`estimate_walk` maximises the restricted
likelihood (steps of 6 % in λ)."""


@lru_cache(maxsize=32)
def _contrasts(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(T, μ) of K = ``k`` trial means: T (K, K − 2) the orthonormal contrasts free of a line
    that diagonalise the walk's covariance C (TᵀT = I, TᵀX = 0, TᵀCT = diag μ)."""
    j = np.arange(1, k + 1, dtype=float)
    x = np.column_stack([np.ones(k), j])
    u, _, _ = np.linalg.svd(x, full_matrices=True)
    null = u[:, 2:]
    mu, v = np.linalg.eigh(null.T @ _walk_cov(j, j) @ null)
    return null @ v, mu


def _estimate_batch(x: np.ndarray, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(w, q) of each row of ``x`` (K trial means) by restricted maximum likelihood,
    ``floor`` one per row (module docstring)."""
    w_hat, best = _reml(x, floor)
    return w_hat, WALK_RATIOS[best] * w_hat


def _reml(x: np.ndarray, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ŵ, the index in :data:`WALK_RATIOS` of λ̂ = q̂/ŵ) of each row of ``x``."""
    t, mu = _contrasts(x.shape[1])
    z2 = (x @ t) ** 2  # (rows, K − 2)
    m = mu.size
    d = 1.0 + WALK_RATIOS[:, None] * mu[None, :]  # (grid, K − 2)
    s = z2 @ (1.0 / d).T / m  # (rows, grid): w profiled out
    w = np.maximum(s, np.asarray(floor, float)[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        loglik = -0.5 * (m * np.log(w) + np.log(d).sum(axis=1) + m * s / w)
    best = np.argmax(np.where(np.isfinite(loglik), loglik, -np.inf), axis=1)
    return w[np.arange(x.shape[0]), best], best


def walk_forecast(offsets: Any, w: float, q: float, trial: Any) -> tuple[np.ndarray, np.ndarray]:
    r"""(δ_n, V_n): the best linear unbiased prediction of the trial offset at trials n
    (real, any) under Eq D1 from the calibration's K trial means, and its error variance
    less the white part of the mean level, w/K, which the curve's band holds (Eq D2).

    With X = [1, j], Σ = w I + q C and c_n = q C(·, n): β̂ = (XᵀΣ⁻¹X)⁻¹XᵀΣ⁻¹x,
    δ_n = z_nᵀβ̂ + c_nᵀΣ⁻¹(x − Xβ̂) with z_n = (1, n), and its error variance
    q |n − 1| − c_nᵀΣ⁻¹c_n + h_nᵀ(XᵀΣ⁻¹X)⁻¹h_n, h_n = z_n − XᵀΣ⁻¹c_n (A. S. Goldberger,
    J. Am. Stat. Assoc. 57, 369 (1962), doi:10.1080/01621459.1962.10480665; the Kalman
    filter's forecast of the same model). q = 0 gives the least-squares line and
    w (1/K + (n − N̄)²/S_xx).
    """
    x = np.asarray(offsets, float).ravel()
    n = np.asarray(trial, float).ravel()
    weights, var = _forecast_weights(x.size, np.array([w]), np.array([q]), n)
    return x @ weights[0], np.maximum(var[0] - w / x.size, 0.0)


def _forecast_weights(
    k: int, w: np.ndarray, q: np.ndarray, n: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(weights (s, K, m), full error variance (s, m)) of :func:`walk_forecast` from K =
    ``k`` trial means for each of the s pairs (``w``, ``q``), at the trials ``n``: the
    forecast at n is weightsᵀ x, linear in the means x."""
    j = np.arange(1, k + 1, dtype=float)
    design = np.column_stack([np.ones(k), j])
    sigma_inv = np.linalg.pinv(w[:, None, None] * np.eye(k) + q[:, None, None] * _walk_cov(j, j))
    sx = sigma_inv @ design  # (s, K, 2)
    gram_inv = np.linalg.pinv(design.T @ sx)  # (s, 2, 2)
    c_n = q[:, None, None] * _walk_cov(j, n)  # (s, K, m)
    z_n = np.vstack([np.ones_like(n), n])  # (2, m)
    h_n = z_n - np.einsum("sia,sim->sam", sx, c_n)  # (s, 2, m)
    # δ = z_nᵀβ̂ + c_nᵀΣ⁻¹(x − Xβ̂), β̂ = (XᵀΣ⁻¹X)⁻¹XᵀΣ⁻¹x: weights Σ⁻¹c_n + Σ⁻¹X G⁻¹ h_n
    weights = sigma_inv @ c_n + np.einsum("sia,sab,sbm->sim", sx, gram_inv, h_n)
    var = (
        q[:, None] * np.abs(n - 1)
        - np.einsum("sim,sij,sjm->sm", c_n, sigma_inv, c_n)
        + np.einsum("sam,sab,sbm->sm", h_n, gram_inv, h_n)
    )
    return weights, var


def drift_terms(ts: Any, trial: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""(δ_n, base, v_n, ν_n) of readings at trials ``trial`` of a model's ``trial_scatter``:
    the shift of ln C by the trend, the variance of a reading about its trial's level
    (σ_w² + τ_u²), the variance of the trend's error at that trial and v_n's degrees of
    freedom (module docstring).

    Without ``random_walk`` (a file before schema 5) the trial offsets are white about the
    line: v_n = (n − N̄)² s_b² (K − 2 degrees of freedom) and the base σ_w² + τ₀², τ₀² the
    ANOVA's between-trial variance less the trend's own part, (b̂² − s_b²) K (K + 1)/12.
    """
    k = int(ts["trials"])
    n = np.asarray(trial, float).ravel()
    drift = ts["drift"]
    b, s_b = (0.0, 0.0) if drift is None else (drift["per_trial"], drift["stderr"])
    shift = b * (n - (k + 1) / 2)
    walk = ts.get("random_walk")
    if walk is None or drift is None:
        spread = max(0.0, b**2 - s_b**2) * k * (k + 1) / 12
        tau0_sq = max(0.0, ts["sigma_between"] ** 2 - spread)
        v = (s_b * (n - (k + 1) / 2)) ** 2
        nu = np.full(n.shape, float(max(k - 2, 1)))
        return shift, np.full(n.shape, ts["sigma_within"] ** 2 + tau0_sq), v, nu
    shift, v = walk_forecast(walk["offsets"], walk["mean_variance"], walk["increment_variance"], n)
    nu = np.full(n.shape, float(max(k - 2, 1)))
    base = ts["sigma_within"] ** 2 + walk["offset_variance"]
    return shift, np.full(n.shape, base), v, nu


def drift_components(ts: Any, every: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`drift_terms` of trials K + 1 … K + ``every``, the trials a reading without its
    number may be at."""
    k = int(ts["trials"])
    return drift_terms(ts, np.arange(k + 1, k + every + 1, dtype=float))


def _normal_cdf(x: np.ndarray) -> np.ndarray:
    """Φ(x) by Abramowitz & Stegun 7.1.26 (``|error|`` < 7.5e-8), vectorised, no SciPy."""
    z = np.abs(x) / np.sqrt(2.0)
    t = 1.0 / (1.0 + 0.3275911 * z)
    poly = t * (
        0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))
    )
    erf = 1.0 - poly * np.exp(-z * z)
    out: np.ndarray = 0.5 * (1.0 + np.sign(x) * erf)
    return out


def mixture_bounds(
    means: np.ndarray, var: np.ndarray, scale: Any, level: float, tails: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """Central ``level`` quantiles of the equal mixture of N(means[j], scale² var[..., j])
    (``scale`` a number or one per reading and component); with ``tails`` (lower, upper),
    its quantiles at those probabilities instead (:func:`calibrated_levels`).

    ``var`` has the components last (one row per reading); bisection, 60 steps on each
    bound (to 1e-15 of the bracket's width).
    """
    sd = scale * np.sqrt(np.maximum(var, 0.0))
    width = 12 * sd.max(axis=-1) + 1e-300
    out = []
    for target in (0.5 * (1 - level), 0.5 * (1 + level)) if tails is None else tails:
        lo = means.min() - width
        hi = means.max() + width
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            with np.errstate(invalid="ignore", divide="ignore"):
                cdf = np.mean(_normal_cdf((mid[..., None] - means) / sd), axis=-1)
            below = cdf < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        out.append(0.5 * (lo + hi))
    return out[0], out[1]


def t_scale(
    var: np.ndarray,
    base: np.ndarray,
    v: np.ndarray,
    dof: float,
    nu_v: np.ndarray,
    level: float,
    t_quantile: Any,
) -> np.ndarray:
    """t_ν(p)/z(p), p = (1 + level)/2, per reading and trial: the normal's widening for
    Satterthwaite's ν = var²/(base²/dof + v²/ν_v) of the scatter ``base`` (``dof``) plus
    the trend's error ``v`` (``nu_v`` degrees of freedom, :func:`drift_terms`)."""
    p = 0.5 * (1 + level)
    b = np.ravel(base)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = var**2 / (b**2 / dof + v**2 / nu_v)
    nu = np.where(np.isfinite(nu) & (nu > 0), nu, dof)
    out: np.ndarray = np.asarray(t_quantile(nu, p), float) / NormalDist().inv_cdf(p)
    return out


BOOTSTRAP_SERIES = 1000
"""Series of K trial means the parametric bootstrap draws from the fitted Eq D1
(:func:`calibrated_levels`)."""

BOOTSTRAP_READINGS = 4
"""Readings it draws at each forecast trial of each series."""

BOOTSTRAP_SEED = 26
"""Its seed: the same model gives the same interval every time it is read."""


def calibrated_levels(ts: Mapping[str, Any], trial: Any, level: float, pooled: bool) -> np.ndarray:
    r"""The probabilities (lower, upper) at which the plug-in predictive distribution's
    quantiles cover ``level`` of a reading at ``trial`` (module docstring: Beran's
    calibration of a prediction region by the parametric bootstrap).

    ``pooled``: the reading is at one of the trials ``trial``, equally likely (the mixture,
    without a trial number); one pair, shape (2,). Else one pair per trial, shape (m, 2).
    Cached on the model's numbers: a model reads the same bounds every time.
    """
    walk = ts["random_walk"]
    n = tuple(float(v) for v in np.ravel(trial))
    key = (
        tuple(walk["offsets"]), walk["mean_variance"], walk["increment_variance"],
        walk["offset_variance"], float(ts["sigma_within"]),
    )  # fmt: skip
    return _levels(key, n, float(level), bool(pooled)).copy()


@lru_cache(maxsize=16)
def _grid_forecast(k: int, n_trials: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(weights (G, K, m), error variance per unit w (G, m)) of :func:`walk_forecast` from K
    = ``k`` trial means at the trials ``n_trials``, for each λ = q/w of
    :data:`WALK_RATIOS` (G of them): the forecast depends on (w, q) through λ only, and
    its error variance is w times a function of λ."""
    n = np.asarray(n_trials, float)
    return _forecast_weights(k, np.ones(WALK_RATIOS.size), WALK_RATIOS, n)


@lru_cache(maxsize=64)
def _levels(
    key: tuple[Any, ...], n_trials: tuple[float, ...], level: float, pooled: bool
) -> np.ndarray:
    """:func:`calibrated_levels` of the model's numbers ``key``."""
    offsets, w, q, tau_sq, sigma_w = key
    k, n = len(offsets), np.asarray(n_trials, float)
    floor, s2 = w - tau_sq, sigma_w**2
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    b = BOOTSTRAP_SERIES
    steps = rng.standard_normal((b, k - 1)) * np.sqrt(q)
    walk = np.concatenate([np.zeros((b, 1)), np.cumsum(steps, axis=1)], axis=1)
    x = walk + rng.standard_normal((b, k)) * np.sqrt(w)
    w_b, best = _reml(x, np.full(b, floor))
    weights, unit_pev = _grid_forecast(k, n_trials)
    shift = np.einsum("sk,skm->sm", x, weights[best])  # the forecast is linear in x
    sd = np.sqrt((s2 + w_b - floor)[:, None] + w_b[:, None] * unit_pev[best])
    # the true offset at n given the series (its line known, 0): simple kriging
    j = np.arange(1, k + 1, dtype=float)
    sigma_inv = np.linalg.pinv(w * np.eye(k) + q * _walk_cov(j, j))
    c_n = q * _walk_cov(j, n)
    mean = x @ sigma_inv @ c_n  # (b, m)
    spread = q * np.abs(n - 1) - np.einsum("im,ij,jm->m", c_n, sigma_inv, c_n)
    spread = np.sqrt(np.maximum(spread, 0.0) + s2 + tau_sq)
    y = mean[..., None] + spread[:, None] * rng.standard_normal((b, n.size, BOOTSTRAP_READINGS))
    tails = [0.5 * (1 - level), 0.5 * (1 + level)]
    if pooled:
        return _pooled_quantiles(y.reshape(b, -1), shift, sd, tails)
    with np.errstate(invalid="ignore", divide="ignore"):
        pit = _normal_cdf((y - shift[..., None]) / sd[..., None])
    return np.quantile(pit.transpose(1, 0, 2).reshape(n.size, -1), tails, axis=1).T


def _mixture_pit(y: np.ndarray, shift: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """Each reading's value of its series' plug-in mixture distribution function:
    y (…, r) against the components shift, sd (…, m) of the same series, in float64 the
    same numbers wherever it is taken (the mean over the components last)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (y[..., None] - shift[..., None, :]) / sd[..., None, :]
        out: np.ndarray = np.mean(_normal_cdf(z), axis=-1)
    return out


def _pooled_quantiles_direct(
    y: np.ndarray, shift: np.ndarray, sd: np.ndarray, tails: list[float]
) -> np.ndarray:
    """The ``tails`` quantiles of every reading's :func:`_mixture_pit` (y: series × readings),
    each taken: time and memory as readings × components, m² in the m trials (the reference
    of :func:`_pooled_quantiles`, and its way where a number is not finite)."""
    step = max(1, int(4e6 // (y.shape[1] * shift.shape[1])))  # blocks of series
    blocks = [_mixture_pit(y[i : i + step], shift[i : i + step], sd[i : i + step])
              for i in range(0, y.shape[0], step)]  # fmt: skip
    return np.quantile(np.concatenate(blocks), tails)


_PIT_SLACK = 2e-7
"""How far the computed mixture distribution function may fall as its argument grows: twice
the error bound of :func:`_normal_cdf` (7.5e-8), around the true one, which does not."""

_ANCHORS = 8
"""Readings of a series' range still in question taken at each refinement."""


def _pooled_quantiles(
    y: np.ndarray, shift: np.ndarray, sd: np.ndarray, tails: list[float]
) -> np.ndarray:
    """:func:`_pooled_quantiles_direct`, to the bit, in time near-linear in the m trials.

    A quantile of the pooled values needs only the two order statistics it interpolates
    between. Each series' readings sorted, its distribution function orders their values
    (to within ``_PIT_SLACK``), so the values taken at some readings bound all the others
    between them. The readings whose bounds leave them in question for either quantile's
    ranks are narrowed by taking ``_ANCHORS`` of them evenly over each series' range in
    question, until few are left, which are taken; the quantiles are then those of the
    values taken, the readings known to lie below put at −1 and those above at 2: the same
    two order statistics, interpolated by the same ``np.quantile``.
    """
    if not (np.isfinite(y).all() and np.isfinite(shift).all() and np.isfinite(sd).all()):
        return _pooled_quantiles_direct(y, shift, sd, tails)
    b, r = y.shape
    ys = np.sort(y, axis=1)
    value = np.full(ys.shape, np.nan)
    size = b * r
    ranks = [(int(np.floor(p * (size - 1))), min(int(np.floor(p * (size - 1))) + 1, size - 1))
             for p in tails]  # fmt: skip
    rows = np.arange(b)[:, None]
    cols = np.linspace(0, r - 1, min(_ANCHORS, r)).round().astype(int)[None, :]
    value[rows, cols] = _mixture_pit(ys[rows, cols], shift, sd)
    while True:
        below, above, todo = _in_question(value, ranks)
        either: np.ndarray = np.any(todo, axis=0)
        if not either.any():
            break
        if either.sum() <= _ANCHORS * np.any(either, axis=1).sum():
            s, i = np.nonzero(either)
            value[s, i] = _mixture_pit(ys[s, i][:, None], shift[s], sd[s])[:, 0]
            continue
        for part in todo:  # each quantile's readings in question: one range per series
            _refine(value, ys, shift, sd, part)
    out = [np.quantile(np.where(lo, -1.0, np.where(hi, 2.0, value)).ravel(), p)
           for p, lo, hi in zip(tails, below, above, strict=True)]  # fmt: skip
    return np.array(out)


def _in_question(
    value: np.ndarray, ranks: list[tuple[int, int]]
) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """For each quantile's ranks (k, k + 1): the readings known to lie below the k-th order
    statistic and above the (k + 1)-th, and (stacked, one layer per quantile) those not yet
    taken that may be either, from the values taken so far (NaN elsewhere)."""
    taken = np.isfinite(value)
    low = np.maximum.accumulate(np.where(taken, value, -np.inf), axis=1) - _PIT_SLACK
    high = np.minimum.accumulate(np.where(taken, value, np.inf)[:, ::-1], axis=1)[:, ::-1]
    high = high + _PIT_SLACK
    low, high = np.where(taken, value, low), np.where(taken, value, high)
    below, above, todo = [], [], []
    for k0, k1 in ranks:
        least = np.partition(low.ravel(), k0)[k0]  # the k-th order statistic is above it
        most = np.partition(high.ravel(), k1)[k1]  # the (k + 1)-th below it
        below.append(high < least)
        above.append(low > most)
        todo.append(~below[-1] & ~above[-1] & ~taken)
    return below, above, np.stack(todo)


def _refine(
    value: np.ndarray, ys: np.ndarray, shift: np.ndarray, sd: np.ndarray, todo: np.ndarray
) -> None:
    """Take ``_ANCHORS`` readings evenly from the first to the last in question (``todo``) of
    each series that has any."""
    series = np.flatnonzero(todo.any(axis=1))
    if not series.size:
        return
    part = todo[series]
    first = np.argmax(part, axis=1)
    last = part.shape[1] - 1 - np.argmax(part[:, ::-1], axis=1)
    frac = np.linspace(0.0, 1.0, _ANCHORS)
    cols = (first[:, None] + frac[None, :] * (last - first)[:, None]).round().astype(int)
    rows = series[:, None]
    value[rows, cols] = _mixture_pit(ys[rows, cols], shift[series], sd[series])


# ---------------------------------------------------------------------------------------------
# held-out trials


@dataclass(frozen=True)
class HeldOutCheck:
    """Coverage of the 95 % prediction interval and strain RMS on held-out trials.

    ``coverage`` and ``rms`` are keyed ``"without_trial"`` and ``"with_trial"``; each
    coverage is ``(share, inside, n, ci_low, ci_high)`` with its Clopper–Pearson 95 %
    interval (the readings of a trial are correlated: the interval is optimistic).
    """

    calibration_trials: tuple[str, ...]
    held_out_trials: tuple[str, ...]
    recalibrate_every: int | None
    coverage: dict[str, tuple[float, int, int, float, float]]
    rms: dict[str, float]

    def as_dict(self) -> dict[str, Any]:
        return {
            "calibration_trials": list(self.calibration_trials),
            "held_out_trials": list(self.held_out_trials),
            "recalibrate_every": self.recalibrate_every,
            "level": 0.95,
            "coverage": {
                k: {"share": s, "inside": i, "n": n, "ci95": [lo, hi]}
                for k, (s, i, n, lo, hi) in self.coverage.items()
            },
            "strain_rms": self.rms,
        }


def clopper_pearson(inside: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper–Pearson) ``level`` interval of a binomial share ``inside``/``n``.

    C. J. Clopper and E. S. Pearson, Biometrika 26, 404 (1934), doi:10.1093/biomet/26.4.404.
    """
    from scipy.stats import beta

    a = 1 - level
    lo = 0.0 if inside == 0 else float(beta.ppf(a / 2, inside, n - inside + 1))
    hi = 1.0 if inside == n else float(beta.ppf(1 - a / 2, inside + 1, n - inside))
    return lo, hi


def check_held_out(
    model: CalibratedModel,
    strain: np.ndarray,
    capacitance: np.ndarray,
    trial_numbers: np.ndarray,
    names: tuple[tuple[str, ...], tuple[str, ...]],
) -> HeldOutCheck:
    """Read held-out readings with ``model`` (calibrated on the other trials), without and
    with their trial number (on the calibration's count), against their known strain."""
    coverage, rms = {}, {}
    for key, trial in (("without_trial", None), ("with_trial", trial_numbers)):
        reading = model.strain(capacitance, trial=trial)
        lo, hi = np.asarray(reading.prediction_lower), np.asarray(reading.prediction_upper)
        inside = int(np.sum((lo <= strain) & (strain <= hi)))
        n = int(strain.size)
        coverage[key] = (inside / n, inside, n, *clopper_pearson(inside, n))
        err = np.asarray(reading.strain, float) - strain
        rms[key] = float(np.sqrt(np.nanmean(err**2)))
    every = model.recalibrate_every
    return HeldOutCheck(names[0], names[1], every, coverage, rms)


def split_trials(groups: Any, k: int) -> tuple[np.ndarray, tuple[str, ...], tuple[str, ...]]:
    """(calibration mask, calibration trials, held-out trials): the last ``k`` trials in
    the order they first appear are held out."""
    import pandas as pd

    if groups is None:
        raise StretchcapError("--validate-trials needs a trial column in DATA")
    g = np.asarray(groups).ravel()
    codes, labels = pd.factorize(g)
    total = len(labels)
    if total < 4:
        raise StretchcapError(
            f"--validate-trials {k}: DATA has {total} trial(s); holding one out needs 4 "
            "(the calibration needs 3 trials for its drift)"
        )
    if not 1 <= k <= total - 3:
        raise StretchcapError(
            f"--validate-trials {k}: DATA has {total} trials; hold out 1 … {total - 3} "
            "(the calibration needs 3 trials for its drift)"
        )
    keep = codes < total - k
    names = tuple(str(v) for v in labels)
    return keep, names[: total - k], names[total - k :]
