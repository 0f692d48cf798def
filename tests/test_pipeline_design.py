"""stretchcap.pipeline.design: the design band's resampling through stats.bootstrap."""

import numpy as np
import pytest

from stretchcap.pipeline.design import predict_within_domain
from stretchcap.stats import bootstrap


def test_sequential_bootstrap_draws_resamples_in_order_and_drops_none():
    # the design band's loop before issue 9: one rng.integers(0, n, n) per resample, in order,
    # a resample the statistic refuses left out; the same seed must give the same numbers
    units = [np.array([float(i), 2.0 * i]) for i in range(5)]

    def statistic(pick):
        total = np.sum(pick, axis=0)
        return None if total[0] < 6 else total

    rng = np.random.default_rng(7)
    kept = []
    for _ in range(300):
        value = statistic([units[i] for i in rng.integers(0, 5, 5)])
        if value is not None:
            kept.append(value)
    expected = np.nanpercentile(np.vstack(kept), [2.5, 97.5], axis=0)
    res = bootstrap(units, statistic, 300, rng=7, method="sequential")
    np.testing.assert_array_equal(res.distribution, np.vstack(kept))  # exact: same draws
    np.testing.assert_array_equal([res.low, res.high], expected)
    np.testing.assert_array_equal(res.estimate, [10.0, 20.0])


def test_sequential_bootstrap_takes_the_callers_estimate_and_one_unit():
    calls = []

    def statistic(pick):
        calls.append(len(pick))
        return np.array([1.0])

    res = bootstrap([object()], statistic, 4, rng=0, method="sequential", estimate=[3.0])
    assert calls == [1, 1, 1, 1]  # the whole data is not evaluated again
    assert res.estimate == pytest.approx([3.0]) and res.low == pytest.approx([1.0])
    empty = bootstrap([1, 2], lambda pick: None, 3, rng=0, method="sequential")
    assert empty.distribution.shape[0] == 0 and np.isnan(empty.low)


def test_predict_within_domain_is_nan_past_a_pole():
    # Eq 4 (linear-elastic) has its pole at ε = 1/ν_t = 2 for ν_t = 0.5
    strain = np.array([0.0, 1.0, 2.5])
    params = {"model": "linear-elastic", "nu_w": 0.3, "nu_t": 0.5}
    c = predict_within_domain(strain, 50e-12, params)
    assert c[0] == pytest.approx(50e-12, rel=1e-12) and np.isfinite(c[1]) and np.isnan(c[2])


def test_summed_moments_fit_equals_pooled_fit_with_repeats():
    """The bootstrap's per-sample moments (issue 13): the fit of a resample with repeated
    samples equals numpy's polyfit and fit_polynomial of the pooled points, to 1e-10
    relative (rounding), covariance included."""
    import numpy as np

    from stretchcap.stats import fit_moments, fit_polynomial, polynomial_moments

    rng = np.random.default_rng(3)
    samples = []
    for k in range(4):
        x = np.sort(rng.uniform(0, 1.5, 30 + k))
        y = 0.3 + 0.06 * x + rng.normal(0, 0.01, x.size)
        y[k] = np.nan  # dropped, as PoissonCurve.fit drops them
        samples.append((x, y))
    pick = [0, 2, 2, 3]
    moments = [polynomial_moments(*samples[i], 1) for i in pick]
    ok = [np.isfinite(samples[i][1]) for i in pick]
    x = np.concatenate([samples[i][0][m] for i, m in zip(pick, ok, strict=True)])
    y = np.concatenate([samples[i][1][m] for i, m in zip(pick, ok, strict=True)])
    fit = fit_moments(moments)
    np.testing.assert_allclose(fit.coefficients, np.polynomial.polynomial.polyfit(x, y, 1), 1e-10)
    ref = fit_polynomial(x, y, 1)
    np.testing.assert_allclose(fit.covariance, ref.covariance, rtol=1e-8)
    assert (fit.n, fit.dof) == (ref.n, ref.dof)
