"""Least-squares fits with confidence and prediction bands, and the bootstrap.

:func:`fit_polynomial` fits y = Σ_k b_k x^k (constant first, as the CLI's ``--nu-w A,B``)
by (weighted) linear least squares and returns a :class:`LinearFit` ("linear" in its
coefficients), whose bands use Student's t with n − p degrees of freedom:

.. math::

    \\hat y(x) \\pm t_{(1+\\ell)/2,\\,n-p} \\sqrt{v(x)^T \\Sigma\\, v(x)}          (S1)

    \\hat y(x) \\pm t_{(1+\\ell)/2,\\,n-p} \\sqrt{v(x)^T \\Sigma\\, v(x) + s^2}      (S2)

(S1) is the confidence band of the mean response, (S2) the prediction band of one new
observation (of unit weight), with v(x) = (1, x, ..., x^d), Σ the coefficient covariance
s² (VᵀWV)⁻¹ and s² the weighted residual variance. Reference: N. R. Draper and H. Smith,
*Applied Regression Analysis*, 3rd ed., Wiley (1998), ch. 3, doi:10.1002/9781118625590.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias, TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import Numeric, like
from stretchcap.errors import StretchcapError

__all__ = [
    "LinearFit",
    "fit_polynomial",
    "Moments",
    "polynomial_moments",
    "fit_moments",
    "fit_summed",
    "BootstrapResult",
    "bootstrap",
    "percentile_band",
    "GroupScatter",
    "group_scatter",
]


@dataclass(frozen=True)
class LinearFit:
    """A least-squares polynomial fit and its uncertainty.

    Attributes
    ----------
    coefficients : numpy.ndarray
        b_0 ... b_d, constant first.
    covariance : numpy.ndarray
        Coefficient covariance Σ, scaled by the residual variance.
    residual_variance : float
        s², the weighted residual sum of squares over ``dof``.
    dof : int
        Degrees of freedom n − (d + 1).
    n : int
        Number of points fitted.
    """

    coefficients: np.ndarray
    covariance: np.ndarray
    residual_variance: float
    dof: int
    n: int

    @property
    def degree(self) -> int:
        """Polynomial degree d."""
        return self.coefficients.size - 1

    @property
    def standard_errors(self) -> np.ndarray:
        """Standard errors of the coefficients (square roots of Σ's diagonal)."""
        return np.asarray(np.sqrt(np.diag(self.covariance)), dtype=float)

    @property
    def intercept(self) -> float:
        """b_0, the value at x = 0."""
        return float(self.coefficients[0])

    @property
    def slope(self) -> float:
        """b_1, the slope at x = 0 (NaN for a constant fit)."""
        return float(self.coefficients[1]) if self.degree >= 1 else float("nan")

    def _design(self, x: np.ndarray) -> np.ndarray:
        return np.vander(np.ravel(x), self.degree + 1, increasing=True)

    def predict(self, x: ArrayLike) -> Numeric:
        """Fitted value at ``x`` (scalar, ndarray or Series in, the same out)."""
        fitted: Numeric = like(self._design(np.asarray(x, dtype=float)) @ self.coefficients, x)
        return fitted

    def _half_width(self, x: ArrayLike, level: float, extra: float) -> np.ndarray:
        if not 0 < level < 1:
            raise StretchcapError(f"level {level!r}: must be between 0 and 1")
        v = self._design(np.asarray(x, dtype=float))
        var = np.einsum("ij,jk,ik->i", v, self.covariance, v) + extra
        from scipy.special import stdtrit  # the t quantile; scipy.stats is far heavier

        t = stdtrit(self.dof, 0.5 + level / 2)
        return np.asarray(t * np.sqrt(var), dtype=float)

    def confidence_band(self, x: ArrayLike, level: float = 0.95) -> tuple[Numeric, Numeric]:
        """Lower and upper bound of the mean response at ``x``, Eq (S1)."""
        return self._band(x, level, 0.0)

    def prediction_band(self, x: ArrayLike, level: float = 0.95) -> tuple[Numeric, Numeric]:
        """Lower and upper bound for one new observation at ``x``, Eq (S2)."""
        return self._band(x, level, self.residual_variance)

    def _band(self, x: ArrayLike, level: float, extra: float) -> tuple[Numeric, Numeric]:
        y = np.asarray(self.predict(np.asarray(x, dtype=float)), dtype=float).ravel()
        h = self._half_width(x, level, extra)
        return like(y - h, x), like(y + h, x)


def fit_polynomial(
    x: ArrayLike, y: ArrayLike, degree: int = 1, weights: ArrayLike | None = None
) -> LinearFit:
    """Fit a polynomial of ``degree`` to (x, y) by (weighted) least squares.

    Parameters
    ----------
    x, y : array-like
        The points; non-finite pairs are refused.
    degree : int, default 1
        Polynomial degree d (1: a straight line).
    weights : array-like, optional
        Relative weights w_i (inverse variances, up to a common factor); default all 1.
        The covariance is scaled by the weighted residual variance, so only ratios matter.

    Returns
    -------
    LinearFit

    Raises
    ------
    StretchcapError
        Mismatched lengths, non-finite values, non-positive weights, or fewer than d + 2
        points (no degree of freedom left for the uncertainty).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=float).ravel()
    if not x.shape == y.shape == w.shape:
        raise StretchcapError(f"x, y, weights: lengths {x.size}, {y.size}, {w.size} differ")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(np.isfinite(w))):
        raise StretchcapError("x, y, weights: non-finite values (drop them before fitting)")
    if np.any(w <= 0):
        raise StretchcapError("weights must be > 0")
    p = int(degree) + 1
    if degree < 0 or x.size < p + 1:
        raise StretchcapError(f"degree {degree}: needs at least {p + 1} points, got {x.size}")
    sw = np.sqrt(w)
    v = np.vander(x, p, increasing=True)
    coef, *_ = np.linalg.lstsq(v * sw[:, None], y * sw, rcond=None)
    resid = (y - v @ coef) * sw
    dof = x.size - p
    s2 = float(resid @ resid / dof)
    _, r = np.linalg.qr(v * sw[:, None])
    if np.linalg.matrix_rank(r) < p:
        raise StretchcapError(f"degree {degree}: x has too few distinct values for the fit")
    r_inv = np.linalg.inv(r)
    cov = s2 * (r_inv @ r_inv.T)
    return LinearFit(coef, cov, s2, dof, x.size)


@dataclass(frozen=True)
class Moments:
    """Sufficient statistics of an unweighted least-squares polynomial fit of one point set.

    The fit of several point sets pooled is the fit of their summed moments
    (:func:`fit_moments`), so a bootstrap over samples refits a resample in O(samples)
    instead of re-pooling every point (O(points)).

    Attributes
    ----------
    vtv : numpy.ndarray
        VᵀV, V the Vandermonde matrix (constant first), shape (d + 1, d + 1).
    vty : numpy.ndarray
        Vᵀy, shape (d + 1,).
    yty : float
        yᵀy.
    n : int
        Number of points.
    x_min, x_max : float
        Range of x (NaN for no points).
    """

    vtv: np.ndarray
    vty: np.ndarray
    yty: float
    n: int
    x_min: float
    x_max: float


def polynomial_moments(x: ArrayLike, y: ArrayLike, degree: int = 1) -> Moments:
    """The :class:`Moments` of the finite (x, y) pairs for a fit of ``degree``."""
    xs = np.asarray(x, dtype=float).ravel()
    ys = np.asarray(y, dtype=float).ravel()
    if xs.shape != ys.shape:
        raise StretchcapError(f"x, y: lengths {xs.size}, {ys.size} differ")
    ok = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[ok], ys[ok]
    v = np.vander(xs, int(degree) + 1, increasing=True)
    lo, hi = (float(xs.min()), float(xs.max())) if xs.size else (np.nan, np.nan)
    return Moments(v.T @ v, v.T @ ys, float(ys @ ys), int(xs.size), lo, hi)


def fit_moments(parts: Sequence[Moments]) -> LinearFit:
    """The least-squares fit of the pooled points behind ``parts`` (repeats count again):
    the same coefficients as :func:`fit_polynomial` of the pooled points (to rounding), the
    covariance s²(VᵀV)⁻¹ from the summed moments.

    Raises
    ------
    StretchcapError
        Fewer than d + 2 points, or too few distinct x values.
    """
    return fit_summed(
        np.sum([m.vtv for m in parts], axis=0),
        np.sum([m.vty for m in parts], axis=0),
        float(sum(m.yty for m in parts)),
        int(sum(m.n for m in parts)),
    )


def fit_summed(vtv: np.ndarray, vty: np.ndarray, yty: float, n: int) -> LinearFit:
    """:func:`fit_moments` of moments already summed (VᵀV, Vᵀy, yᵀy, number of points)."""
    p = vty.size
    if n < p + 1:
        raise StretchcapError(f"degree {p - 1}: needs at least {p + 1} points, got {n}")
    scale = np.sqrt(np.diag(vtv))
    # rank test on the scaled normal matrix: too few distinct x values make it singular
    if not np.all(scale > 0) or np.linalg.det(vtv / np.outer(scale, scale)) < _SINGULAR:
        raise StretchcapError(f"degree {p - 1}: x has too few distinct values for the fit")
    inv = np.linalg.inv(vtv)
    coef = inv @ vty
    dof = n - p
    s2 = max(float(yty - 2.0 * coef @ vty + coef @ vtv @ coef), 0.0) / dof
    return LinearFit(coef, s2 * inv, s2, dof, n)


_SINGULAR = 1e-12  # ours: determinant of the scaled VᵀV below which x is degenerate


@dataclass(frozen=True)
class BootstrapResult:
    """Percentile bootstrap: the statistic on the data, its interval, its resamples."""

    estimate: np.ndarray | float
    low: np.ndarray | float
    high: np.ndarray | float
    standard_error: np.ndarray | float
    distribution: np.ndarray


_Unit = TypeVar("_Unit")
_Statistic: TypeAlias = float | np.ndarray | None
"""What a bootstrap's statistic gives for one resample (None: drop it, "sequential" only)."""


@overload
def bootstrap(
    samples: ArrayLike,
    statistic: Callable[[np.ndarray], _Statistic],
    n_resamples: int = ...,
    rng: np.random.Generator | int | None = ...,
    level: float = ...,
    *,
    method: Literal["scipy"] = ...,
    estimate: ArrayLike | None = ...,
) -> BootstrapResult: ...
@overload
def bootstrap(
    samples: np.ndarray,
    statistic: Callable[[np.ndarray], _Statistic],
    n_resamples: int = ...,
    rng: np.random.Generator | int | None = ...,
    level: float = ...,
    *,
    method: Literal["sequential"],
    estimate: ArrayLike | None = ...,
) -> BootstrapResult: ...
@overload
def bootstrap(
    samples: Sequence[_Unit],
    statistic: Callable[[list[_Unit]], _Statistic],
    n_resamples: int = ...,
    rng: np.random.Generator | int | None = ...,
    level: float = ...,
    *,
    method: Literal["sequential"],
    estimate: ArrayLike | None = ...,
) -> BootstrapResult: ...
def bootstrap(
    samples: ArrayLike | Sequence[object],
    statistic: Callable[..., _Statistic],
    n_resamples: int = 9999,
    rng: np.random.Generator | int | None = None,
    level: float = 0.95,
    *,
    method: Literal["scipy", "sequential"] = "scipy",
    estimate: ArrayLike | None = None,
) -> BootstrapResult:
    """Percentile bootstrap interval of ``statistic`` over independent units.

    The units are the rows (first axis) of ``samples``: a 1-D array of values, or a 2-D
    array with one row per sample (say, a ν(ε) curve per specimen on a common strain grid).
    Rows are drawn with replacement, ``statistic`` is applied to each resample (it may
    return a scalar or an array, e.g. a mean curve), and the interval is the
    (1 ∓ level)/2 percentiles of the resampled statistics (scipy's ``method="percentile"``).

    Parameters
    ----------
    samples : array-like or sequence
        Units along the first axis; with ``method="sequential"`` any sequence (objects
        such as one sample's records, or groups of rows).
    statistic : callable
        ``statistic(resampled_samples) -> scalar or ndarray``. With
        ``method="sequential"`` it may return None to drop that resample (a refit that
        fails, a resample lacking something the data has).
    n_resamples : int, default 9999
    rng : numpy.random.Generator or int, optional
        Generator (or seed for ``np.random.default_rng``).
    level : float, default 0.95
        Confidence level of the interval.
    method : {"scipy", "sequential"}, default "scipy"
        ``"scipy"``: :func:`scipy.stats.bootstrap` draws (numeric units, at least 2).
        ``"sequential"``: one resample at a time, the indices ``rng.integers(0, n, n)``
        drawn in order (one unit is accepted); the statistic gets the units picked (a list,
        or rows of an ndarray); NaN-ignoring percentiles of the kept resamples, whose
        statistics ``distribution`` stacks (one row each; empty when none was kept).
    estimate : array-like, optional
        ``"sequential"`` only: the statistic on the whole data, when the caller has it.

    Reference: B. Efron and R. J. Tibshirani, *An Introduction to the Bootstrap*, Chapman &
    Hall (1993), ch. 13, doi:10.1201/9780429246593.
    """
    if method == "sequential":
        return _sequential_bootstrap(samples, statistic, n_resamples, rng, level, estimate)
    if method != "scipy":
        raise StretchcapError(f"method {method!r}: expected 'scipy' or 'sequential'")
    if estimate is not None:
        raise StretchcapError("estimate: only for method='sequential'")
    data = np.asarray(samples, dtype=float)
    if data.ndim == 0 or data.shape[0] < 2:
        raise StretchcapError("bootstrap: need at least 2 samples")
    if not 0 < level < 1:
        raise StretchcapError(f"level {level!r}: must be between 0 and 1")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    index = np.arange(data.shape[0])
    import scipy.stats

    result = scipy.stats.bootstrap(
        (index,),
        lambda i: np.asarray(statistic(data[i.astype(int)]), dtype=float),
        n_resamples=n_resamples,
        confidence_level=level,
        method="percentile",
        vectorized=False,
        rng=gen,
    )
    estimate = np.asarray(statistic(data), dtype=float)
    out = [
        estimate,
        result.confidence_interval.low,
        result.confidence_interval.high,
        result.standard_error,
    ]
    scalar = estimate.ndim == 0
    est, low, high, se = (float(v) if scalar else np.asarray(v) for v in out)
    return BootstrapResult(est, low, high, se, np.asarray(result.bootstrap_distribution))


def percentile_band(
    distribution: ArrayLike, level: float = 0.95, axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """The (1 ∓ level)/2 percentiles of resampled statistics along ``axis``, NaN ignored.

    The percentile interval of a bootstrap distribution (Efron and Tibshirani, ch. 13).
    """
    if not 0 < level < 1:
        raise StretchcapError(f"level {level!r}: must be between 0 and 1")
    # the percentiles in %, rounded so that 0.95 gives exactly 2.5, 97.5
    tails = [round(50.0 * (1.0 - level), 12), round(50.0 * (1.0 + level), 12)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices give NaN
        low, high = np.nanpercentile(np.asarray(distribution, dtype=float), tails, axis=axis)
    return np.asarray(low), np.asarray(high)


def _sequential_bootstrap(
    samples: ArrayLike | Sequence[object],
    statistic: Callable[..., _Statistic],
    n_resamples: int,
    rng: np.random.Generator | int | None,
    level: float,
    estimate: ArrayLike | None,
) -> BootstrapResult:
    """``bootstrap(..., method="sequential")``: one resample drawn and evaluated at a time."""
    n = len(samples)  # type: ignore[arg-type]
    if n < 1:
        raise StretchcapError("bootstrap: need at least 1 sample")
    if not 0 < level < 1:
        raise StretchcapError(f"level {level!r}: must be between 0 and 1")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    kept = []
    for _ in range(int(n_resamples)):
        index = gen.integers(0, n, n)
        if isinstance(samples, np.ndarray):
            pick: np.ndarray | list[object] = samples[index]
        else:
            pick = [samples[i] for i in index]  # type: ignore[index]
        value = statistic(pick)
        if value is not None:
            kept.append(np.asarray(value, dtype=float))
    full = statistic(samples) if estimate is None else estimate
    if full is None:  # the whole data gives no statistic: NaN of the resamples' shape
        full = np.full(np.shape(kept[0]) if kept else (), np.nan)
    est = np.asarray(full, dtype=float)
    if not kept:
        dist = np.empty((0, *est.shape))
        low = high = se = np.full(est.shape, np.nan)
    else:
        dist = np.stack(kept)
        low, high = percentile_band(dist, level)
        with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns, one resample
            se = np.nanstd(dist, axis=0, ddof=1)
    if est.ndim == 0:
        return BootstrapResult(float(est), float(low), float(high), float(se), dist)
    return BootstrapResult(est, np.asarray(low), np.asarray(high), np.asarray(se), dist)


# ---------------------------------------------------------------------------------------------
# scatter within and between groups (trials) of residuals


@dataclass(frozen=True)
class GroupScatter:
    """Scatter of values (residuals) within and between groups, and the groups' drift.

    Attributes
    ----------
    within : float
        σ_w, the standard deviation of a value about its group's mean [unit of the values].
    between : float
        τ, the standard deviation of the groups' own offsets (0 where the groups' means
        scatter no more than their within-group scatter explains).
    dof : float
        Degrees of freedom of σ_w² + τ² (Satterthwaite's approximation).
    groups : int
        Number of groups.
    drift, drift_stderr, drift_p : float
        Slope of the groups' means against their order (per group), its standard error and
        the two-sided p-value of a slope of zero (Student's t, groups − 2 degrees of
        freedom); NaN with fewer than 3 groups.
    """

    within: float
    between: float
    dof: float
    groups: int
    drift: float
    drift_stderr: float
    drift_p: float

    @property
    def total(self) -> float:
        """√(σ_w² + τ²): the scatter of one value of a new group about the common mean."""
        return float(np.hypot(self.within, self.between))


def group_scatter(values: ArrayLike, groups: ArrayLike) -> GroupScatter:
    r"""One-way random-effects decomposition of ``values`` by ``groups``, and their drift.

    The model is value = μ + u_g + e, with a group offset u_g ~ N(0, τ²) and a scatter
    e ~ N(0, σ_w²) within a group. With the mean squares within (MSW, N − G degrees of
    freedom) and between groups (MSB, G − 1), and n₀ = (N − Σ n_g²/N)/(G − 1) values per
    group (the unbalanced form), the ANOVA estimators are σ_w² = MSW and
    τ² = max(0, (MSB − MSW)/n₀). A value of a new group scatters by σ_w² + τ² about μ; as
    MSB/n₀ + (1 − 1/n₀) MSW its degrees of freedom follow Satterthwaite's approximation
    (N − G where τ² is 0). The drift is the least-squares slope of the groups' means
    against their order, :func:`scipy.stats.linregress`.

    For the residuals of a fit with p coefficients the degrees of freedom counted here
    leave out the p the fit used: σ_w comes out low and the dof high by about p/(N − G)
    relatively (about 4 % for the StretchSense calibration, N = 80, G = 10, p = 3; more for
    a short calibration). We keep the textbook form of independent values.

    Parameters
    ----------
    values : array_like
        The values (e.g. residuals of a fit).
    groups : array_like of int
        Group of each value, 0 … G − 1 in the order the groups were taken (time).

    References
    ----------
    S. R. Searle, G. Casella and C. E. McCulloch, *Variance Components*, Wiley (1992),
    §3.5–3.6 (the unbalanced one-way ANOVA estimators), doi:10.1002/9780470316856;
    F. E. Satterthwaite, Biometrics Bulletin 2, 110 (1946), doi:10.2307/3002019.
    """
    from scipy.stats import linregress

    v = np.asarray(values, float).ravel()
    g = np.asarray(groups).ravel()
    if g.shape != v.shape or g.dtype.kind not in "iu" or (g.size and g.min() < 0):
        raise StretchcapError("group_scatter: groups must be one integer >= 0 per value")
    sizes = np.bincount(g)
    if np.any(sizes == 0) or sizes.size < 2 or v.size <= sizes.size:
        raise StretchcapError(
            f"group_scatter: needs 2 or more groups (0 … G − 1, none empty) and more values "
            f"than groups (got {sizes.size} groups, {v.size} values)"
        )
    n, k = v.size, sizes.size
    means = np.bincount(g, weights=v) / sizes
    msw = float(np.sum((v - means[g]) ** 2) / (n - k))
    msb = float(np.sum(sizes * (means - v.mean()) ** 2) / (k - 1))
    n0 = float(n - np.sum(sizes**2) / n) / (k - 1)
    tau2 = max(0.0, (msb - msw) / n0)
    if tau2 > 0:
        a, b = msb / n0, msw * (1 - 1 / n0)
        dof = float((a + b) ** 2 / (a**2 / (k - 1) + b**2 / (n - k)))
    else:
        dof = float(n - k)
    drift = stderr = p = float("nan")
    if k >= 3:
        fit = linregress(np.arange(k, dtype=float), means)
        drift, stderr, p = float(fit.slope), float(fit.stderr), float(fit.pvalue)
    return GroupScatter(float(np.sqrt(msw)), float(np.sqrt(tau2)), float(dof), k, drift, stderr, p)
