r"""A deployed sensor's prediction interval when its trial is not known, and the check of a
calibration on held-out trials (``stretchcap calibrate --validate-trials K``).

A sensor calibrated on trials 1 … K and recalibrated every N trials is read, between two
calibrations, at one of the trials K + 1 … K + N; without its number, that trial is
unknown. Each trial n shifts ln C by the drift δ_n = b (n − N̄), N̄ = (K + 1)/2, with the
variance of the slope's part (n − N̄)² s_b²; about its trial's offset a reading scatters by
σ_w² + τ₀², the scatter within a trial and the between-trial scatter the trend leaves,
τ₀² = max(0, τ² − b² (K² − 1)/12) (τ² holds the drift's own spread over K equally spaced
trials). A reading's ln c − ln C(ε) is then the equal mixture over n of the normals
N(δ_n, σ_w² + τ₀² + (n − N̄)² s_b² + s_c²(ε)) (s_c² the curve's own variance), and the
prediction interval holds its central ``level`` quantiles. The t-distribution of the
estimated scatter and slope is carried by scaling each normal's standard deviation by
t_ν(p)/z(p), p = (1 + level)/2, ν Satterthwaite's degrees of freedom of that trial's
variance (the scatter's ν, the slope's K − 2): the same quantile at the level asked for.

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


def drift_components(ts: Any, every: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(δ_n, v_n, τ₀²) of trials K + 1 … K + ``every`` of a model's ``trial_scatter``:
    their shifts of ln C, the variances of the shifts' slope part, and the between-trial
    scatter the drift leaves (module docstring)."""
    k = int(ts["trials"])
    drift = ts["drift"]
    offset = np.arange(k + 1, k + every + 1, dtype=float) - (k + 1) / 2
    b, s_b = (0.0, 0.0) if drift is None else (drift["per_trial"], drift["stderr"])
    tau0_sq = max(0.0, ts["sigma_between"] ** 2 - b**2 * (k**2 - 1) / 12)
    return b * offset, (s_b * offset) ** 2, tau0_sq


def _normal_cdf(x: np.ndarray) -> np.ndarray:
    """Φ(x) by Abramowitz & Stegun 7.1.26 (|error| < 7.5e-8), vectorised, no SciPy."""
    z = np.abs(x) / np.sqrt(2.0)
    t = 1.0 / (1.0 + 0.3275911 * z)
    poly = t * (
        0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))
    )
    erf = 1.0 - poly * np.exp(-z * z)
    return 0.5 * (1.0 + np.sign(x) * erf)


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
    trials: int,
    level: float,
    t_quantile: Any,
) -> np.ndarray:
    """t_ν(p)/z(p), p = (1 + level)/2, per reading and trial: the normal's widening for
    Satterthwaite's ν = var²/(base²/dof + v²/(K − 2)) of the scatter ``base`` (``dof``)
    plus the drift's slope part ``v`` (K − 2 degrees of freedom, K ``trials``)."""
    p = 0.5 * (1 + level)
    b = np.ravel(base)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = var**2 / (b**2 / dof + v**2 / max(trials - 2, 1))
    nu = np.where(np.isfinite(nu) & (nu > 0), nu, dof)
    return np.asarray(t_quantile(nu, p), float) / NormalDist().inv_cdf(p)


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
