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

**Estimating (w, q)** from the calibration's trials only (:func:`estimate_walk`): the
residual mean square of the x_j about their least-squares line, Q₁, and the mean square of
their successive differences about its mean, Q₂ (their ratio is von Neumann's: 2 for white
offsets, small for a walk; J. von Neumann, Ann. Math. Stat. 12, 367 (1941),
doi:10.1214/aoms/1177731677), are both free of the line; equating them to their
expectations, linear in (w, q), gives the estimates (the ANOVA way of variance components:
S. R. Searle, G. Casella and C. E. McCulloch, *Variance Components*, Wiley (1992), ch. 5,
doi:10.1002/9780470316856). A negative q is set to 0 (w = Q₁); a w below its floor is held
there (q from Q₂).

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
the prediction interval holds its central ``level`` quantiles (:func:`mixture_bounds`).
The t-distribution of the estimated variances is carried by scaling each normal's standard
deviation by t_ν(p)/z(p), p = (1 + level)/2, ν Satterthwaite's degrees of freedom of that
trial's variance: the within-and-between scatter's ν and K − 2 for V_n (the K − 2
contrasts of the trial means free of the line that both Q₁ and Q₂ are made of; the
separate estimates of w and q have fewer, but their sum is what the interval needs).

**With a trial number** the reading is that one normal at its n, with the same ν.

**What 10 trials can carry** (the Monte-Carlo gate, tests/test_deployment.py): a walk they
cannot rule out is carried; where there is none its estimate is 0 about half the time and
positive otherwise (a variance estimate truncated at 0 is biased up), so the interval
over-covers a straight-line drift (about 97.5 % for 95 %); a strong walk's variance is
estimated from 8 contrasts and the plug-in interval under-covers it (about 91 %).
Nothing is tuned to either: both are stated where they are measured.

A model file before schema 5 has no ``random_walk``: its offsets are white about the line,
V_n = (n − N̄)² s_b² and the white part τ₀² = τ² − (b̂² − s_b²) K (K + 1)/12, the ANOVA's
between-trial variance τ² less the line's own spread over K equally spaced trials.

Split-conformal intervals would need at least 19 exchangeable groups at 95 %; 10 drifting
trials are neither, hence this model-based route.
"""

from __future__ import annotations

from dataclasses import dataclass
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


def _forms(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(P₁, P₂, A, C) of K = ``k`` trial means (module docstring): the quadratic forms of the
    residual mean square about the trend and of the successive differences' mean square
    about their mean, A their expectations' coefficients of (w, q), C the walk's covariance."""
    j = np.arange(1, k + 1, dtype=float)
    x = np.column_stack([np.ones(k), j])
    p1 = (np.eye(k) - x @ np.linalg.pinv(x)) / (k - 2)
    d = np.diff(np.eye(k), axis=0)
    p2 = d.T @ (np.eye(k - 1) - 1.0 / (k - 1)) @ d / (k - 2)
    c = _walk_cov(j, j)
    a = np.array([[np.trace(p1), np.trace(p1 @ c)], [np.trace(p2), np.trace(p2 @ c)]])
    return p1, p2, a, c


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
    p1, p2, a, _ = _forms(x.size)
    q1, q2 = float(x @ p1 @ x), float(x @ p2 @ x)
    w, q = np.linalg.solve(a, [q1, q2])
    if q < 0:
        w, q = q1 / a[0, 0], 0.0
    if w < floor:
        w, q = floor, max(0.0, (q2 - a[1, 0] * floor) / a[1, 1])
    return {
        "increment_variance": float(q),
        "mean_variance": float(w),
        "offset_variance": float(w - floor),
        "offsets": [float(v) for v in x],
    }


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
    k = x.size
    j = np.arange(1, k + 1, dtype=float)
    design = np.column_stack([np.ones(k), j])
    sigma_inv = np.linalg.pinv(w * np.eye(k) + q * _walk_cov(j, j))
    gram_inv = np.linalg.pinv(design.T @ sigma_inv @ design)
    beta = gram_inv @ design.T @ sigma_inv @ x
    c_n = q * _walk_cov(j, n)  # (K, m)
    z_n = np.vstack([np.ones_like(n), n])  # (2, m)
    shift = z_n.T @ beta + c_n.T @ (sigma_inv @ (x - design @ beta))
    h_n = z_n - design.T @ sigma_inv @ c_n
    var = (
        q * np.abs(n - 1)
        - np.einsum("im,ij,jm->m", c_n, sigma_inv, c_n)
        + np.einsum("im,ij,jm->m", h_n, gram_inv, h_n)
    )
    return shift, np.maximum(var - w / k, 0.0)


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
    """Φ(x) by Abramowitz & Stegun 7.1.26 (|error| < 7.5e-8), vectorised, no SciPy."""
    z = np.abs(x) / np.sqrt(2.0)
    t = 1.0 / (1.0 + 0.3275911 * z)
    poly = t * (
        0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))
    )
    erf = 1.0 - poly * np.exp(-z * z)
    out: np.ndarray = 0.5 * (1.0 + np.sign(x) * erf)
    return out


def mixture_bounds(
    means: np.ndarray, var: np.ndarray, scale: Any, level: float
) -> tuple[np.ndarray, np.ndarray]:
    """Central ``level`` quantiles of the equal mixture of N(means[j], scale² var[..., j])
    (``scale`` a number or one per reading and component).

    ``var`` has the components last (one row per reading); bisection, 60 steps on each
    bound (to 1e-15 of the bracket's width).
    """
    sd = scale * np.sqrt(np.maximum(var, 0.0))
    width = 12 * sd.max(axis=-1) + 1e-300
    out = []
    for target in (0.5 * (1 - level), 0.5 * (1 + level)):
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
    if not 1 <= k <= total - 3:
        raise StretchcapError(
            f"--validate-trials {k}: DATA has {total} trials; hold out 1 … {total - 3} "
            "(the calibration needs 3 trials for its drift)"
        )
    keep = codes < total - k
    names = tuple(str(v) for v in labels)
    return keep, names[: total - k], names[total - k :]
