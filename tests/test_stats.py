"""Tests of stretchcap.stats: fits against scipy, band coverage by simulation, bootstrap."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.stats
from numpy.testing import assert_allclose

from stretchcap.errors import StretchcapError
from stretchcap.stats import bootstrap, fit_polynomial, group_scatter, percentile_band


def _line(seed: int, n: int = 25):
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n)
    return x, 2.0 + 3.0 * x + rng.normal(0.0, 0.1, n)


def test_line_matches_scipy_linregress():
    x, y = _line(1)
    fit = fit_polynomial(x, y, 1)
    ref = scipy.stats.linregress(x, y)
    # the same estimator: agreement to rounding
    assert_allclose(fit.coefficients, [ref.intercept, ref.slope], rtol=1e-12)
    assert_allclose(fit.standard_errors, [ref.intercept_stderr, ref.stderr], rtol=1e-10)
    assert fit.dof == 23 and fit.degree == 1


def test_quadratic_matches_numpy_polyfit_cov():
    x, y = _line(2)
    y = y + 0.5 * x**2
    fit = fit_polynomial(x, y, 2)
    coef, cov = np.polyfit(x, y, 2, cov=True)  # highest power first
    assert_allclose(fit.coefficients, coef[::-1], rtol=1e-10)
    assert_allclose(fit.covariance, cov[::-1, ::-1], rtol=1e-8)


def test_weights_equal_repeats():
    x, y = _line(3, n=10)
    w = np.arange(1, 11)
    fit = fit_polynomial(x, y, 1, weights=w)
    rep = fit_polynomial(np.repeat(x, w), np.repeat(y, w), 1)
    assert_allclose(fit.coefficients, rep.coefficients, rtol=1e-10)  # same normal equations


@pytest.mark.parametrize("kind", ["confidence_band", "prediction_band"])
def test_band_coverage(kind):
    # fraction of simulated data sets whose 95 % band holds the truth (mean line, or one new
    # observation) at x = 1.5 (extrapolated); 400 runs: binomial σ ≈ 1.1 %, tolerance 3.5 %
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(400):
        x = np.linspace(0.0, 1.0, 15)
        y = 1.0 + 2.0 * x + rng.normal(0.0, 0.2, x.size)
        lo, hi = getattr(fit_polynomial(x, y, 1), kind)(1.5)
        truth = 4.0 + (rng.normal(0.0, 0.2) if kind == "prediction_band" else 0.0)
        hits += lo <= truth <= hi
    assert abs(hits / 400 - 0.95) < 0.035


def test_band_grows_with_extrapolation_and_types():
    fit = fit_polynomial(*_line(4), 1)
    w = [np.subtract(*fit.confidence_band(x)[::-1]) for x in (0.5, 1.0, 1.5)]
    assert w[0] < w[1] < w[2]
    assert isinstance(fit.predict(0.5), float)
    assert isinstance(fit.predict(np.array([0.5, 1.0])), np.ndarray)
    s = pd.Series([0.5, 1.0], index=[10, 20])
    lo, hi = fit.prediction_band(s)
    assert isinstance(lo, pd.Series) and list(lo.index) == [10, 20] and (hi > lo).all()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([0, 1], [0, 1], 1), "needs at least 3 points"),
        (([0, 1, 2], [0, 1], 1), "lengths 3, 2, 3 differ"),
        (([0, 1, np.nan], [0, 1, 2], 1), "non-finite"),
        (([1, 1, 1, 1], [0, 1, 2, 3], 1), "too few distinct"),
    ],
)
def test_fit_errors(args, match):
    with pytest.raises(StretchcapError, match=match):
        fit_polynomial(*args)
    with pytest.raises(StretchcapError, match="weights must be > 0"):
        fit_polynomial([0, 1, 2], [0, 1, 2], 1, weights=[1, 0, 1])


def test_bootstrap_mean_interval():
    rng = np.random.default_rng(5)
    data = rng.normal(10.0, 2.0, 200)
    res = bootstrap(data, np.mean, n_resamples=2000, rng=np.random.default_rng(6))
    # the bootstrap SE of the mean ≈ s/√n within ~5 % for n = 200 (Efron & Tibshirani, ch. 5)
    assert_allclose(res.standard_error, data.std(ddof=1) / np.sqrt(200), rtol=0.08)
    t = scipy.stats.t.interval(0.95, 199, data.mean(), data.std(ddof=1) / np.sqrt(200))
    assert_allclose([res.low, res.high], t, atol=0.1)  # percentile vs t interval, ~0.3 SE
    assert res.estimate == data.mean() and res.distribution.shape == (2000,)


def test_bootstrap_rows_and_vector_statistic():
    rng = np.random.default_rng(8)
    curves = 0.3 + 0.06 * np.linspace(0, 1.5, 7) + rng.normal(0, 0.01, (6, 7))  # 6 samples
    res = bootstrap(curves, lambda c: c.mean(axis=0), n_resamples=500, rng=9)
    assert res.estimate.shape == (7,) and np.all(res.low <= res.estimate)
    assert np.all(res.estimate <= res.high)
    again = bootstrap(curves, lambda c: c.mean(axis=0), n_resamples=500, rng=9)
    assert_allclose(again.low, res.low)  # deterministic for a seed
    with pytest.raises(StretchcapError, match="at least 2 samples"):
        bootstrap([1.0], np.mean)


def test_percentile_band_is_scipys_percentile_interval_of_the_distribution():
    # scipy.stats.bootstrap(method="percentile") takes the (1 ∓ level)/2 percentiles of its
    # bootstrap distribution: the same interval from that distribution
    rng = np.random.default_rng(4)
    res = scipy.stats.bootstrap(
        (rng.normal(size=40),), np.mean, n_resamples=999, method="percentile", rng=rng
    )
    low, high = percentile_band(res.bootstrap_distribution, 0.95)
    assert_allclose([low, high], [res.confidence_interval.low, res.confidence_interval.high])
    # along an axis, NaN left out
    dist = np.array([[0.0, 1.0], [1.0, np.nan], [2.0, 3.0]])
    low, high = percentile_band(dist, 0.5)
    assert_allclose(low, [0.5, 1.5])
    assert_allclose(high, [1.5, 2.5])
    with pytest.raises(StretchcapError, match="level"):
        percentile_band(dist, 1.0)


# --- scatter within and between groups -----------------------------------------------------------


def _grouped(rng, tau, sigma, sizes, drift=0.0):
    groups = np.repeat(np.arange(len(sizes)), sizes)
    offsets = rng.normal(0, tau, len(sizes)) + drift * np.arange(len(sizes))
    return offsets[groups] + rng.normal(0, sigma, groups.size), groups


def test_group_scatter_recovers_known_components():
    """Many groups: the ANOVA estimators land on the τ and σ_w drawn (tolerance: their
    sampling spread at 400 groups is about 4 % for τ, 1 % for σ_w)."""
    rng = np.random.default_rng(5)
    sizes = rng.integers(3, 12, 400)  # unbalanced
    v, g = _grouped(rng, 0.02, 0.01, sizes)
    gs = group_scatter(v, g)
    assert gs.groups == 400
    assert gs.between == pytest.approx(0.02, rel=0.12)
    assert gs.within == pytest.approx(0.01, rel=0.04)
    assert gs.total == pytest.approx(np.hypot(gs.within, gs.between), rel=1e-15)
    assert abs(gs.drift) < 3 * gs.drift_stderr  # no drift drawn
    same = group_scatter(rng.normal(0, 0.01, 400), np.repeat(np.arange(40), 10))
    assert same.between < 0.005 and same.within == pytest.approx(0.01, rel=0.1)


def test_group_scatter_dof_is_satterthwaites():
    """The degrees of freedom describe the spread of σ_w² + τ²: over 4000 data sets of
    10 groups × 8 values, Var(σ̂²) ≈ 2 σ⁴/ν (Satterthwaite); within 15 % (the Monte Carlo
    spread of a variance of 4000 draws is about 4 %, the approximation's own error larger)."""
    rng = np.random.default_rng(11)
    fits = [group_scatter(*_grouped(rng, 0.02, 0.01, [8] * 10)) for _ in range(4000)]
    total2 = np.array([f.total**2 for f in fits])
    dof = np.median([f.dof for f in fits])
    implied = 2 * np.mean(total2) ** 2 / np.var(total2)
    assert 1 < dof < 79 and implied == pytest.approx(dof, rel=0.15)


def test_group_scatter_drift_is_linregress_of_the_means():
    rng = np.random.default_rng(2)
    v, g = _grouped(rng, 0.001, 0.003, [8] * 10, drift=-0.002)
    gs = group_scatter(v, g)
    means = pd.Series(v).groupby(g).mean().to_numpy()
    ref = scipy.stats.linregress(np.arange(10), means)
    assert gs.drift == pytest.approx(ref.slope, rel=1e-12) and gs.drift_p < 1e-4
    assert gs.drift_stderr == pytest.approx(ref.stderr, rel=1e-12)
    two = group_scatter(v[g < 2], g[g < 2])
    assert np.isnan(two.drift) and np.isnan(two.drift_p)


@pytest.mark.parametrize(
    "values, groups",
    [
        ([1.0, 2.0, 3.0], [0, 0, 0]),
        ([1.0, 2.0], [0, 1]),
        ([1.0, 2.0, 3.0], [0, 2, 2]),
        ([1.0, 2.0], [0.0, 1.0]),
        ([1.0, 2.0, 3.0], [0, 1]),
    ],
)
def test_group_scatter_refuses(values, groups):
    with pytest.raises(StretchcapError, match="group_scatter"):
        group_scatter(values, groups)
