"""Tests of stretchcap.poisson: Eqs 2 and 3 of the paper, their inverses and the fits."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from stretchcap import poisson
from stretchcap.errors import StretchcapError
from stretchcap.poisson import PoissonCurve


def test_incompressible_hencky_is_one_half():
    # an incompressible isotropic material: w = w0 (1+ε)^(-1/2) exactly, so Eq 3 gives 0.5
    e = np.array([0.1, 0.5, 1.5])
    lateral = (1 + e) ** -0.5 - 1
    assert_allclose(poisson.hencky(e, lateral), 0.5, rtol=1e-12)


def test_cauchy_of_incompressible_falls_with_strain():
    # Figure 1c of the paper: for silicone the Cauchy ratio falls strongly while Hencky stays 0.5;
    # at 150 %: (1 - 2.5^-0.5)/1.5 = 0.2450 (exact arithmetic)
    lateral = 2.5**-0.5 - 1
    assert_allclose(poisson.cauchy(1.5, lateral), (1 - 2.5**-0.5) / 1.5, rtol=1e-12)
    assert poisson.cauchy(1.5, lateral) < 0.25 < poisson.cauchy(0.01, 1.01**-0.5 - 1)


@pytest.mark.parametrize("definition", ["hencky", "cauchy"])
def test_lateral_strain_inverts_the_ratio(definition):
    e = np.linspace(0.05, 1.5, 30)
    nu = 0.3 + 0.06 * e
    lat = poisson.lateral_strain(nu, e, definition)
    back = poisson.hencky(e, lat) if definition == "hencky" else poisson.cauchy(e, lat)
    assert_allclose(back, nu, rtol=1e-12)


def test_zero_strain_gives_nan_not_an_error():
    assert np.isnan(poisson.hencky(0.0, 0.0))
    assert np.isnan(poisson.cauchy(0.0, 0.0))


def test_type_in_is_type_out():
    s = pd.Series([0.1, 0.2], index=["a", "b"])
    out = poisson.hencky(s, -0.03 * s)
    assert isinstance(out, pd.Series) and list(out.index) == ["a", "b"]
    assert isinstance(poisson.hencky(0.1, -0.03), float)
    assert isinstance(poisson.hencky(np.array([0.1]), np.array([-0.03])), np.ndarray)


def test_cauchy_lateral_dimension_must_stay_positive():
    with pytest.raises(StretchcapError, match="non-positive"):
        poisson.lateral_strain(0.7, 1.5, "cauchy")


@pytest.mark.parametrize("bad", [-1.0, -2.0, np.nan])
def test_bad_strain_is_refused_with_its_value(bad):
    with pytest.raises(StretchcapError, match="axial_strain"):
        poisson.hencky(bad, 0.0)


def test_ratio_series_from_dimensions():
    L = 0.1 * np.array([1.0, 1.5, 2.0, 2.5])
    w = 0.01 * (L / 0.1) ** -0.35
    nu = poisson.ratio_series(L, w)
    assert np.isnan(nu[0])
    assert_allclose(nu[1:], 0.35, rtol=1e-12)


def test_fit_recovers_a_line_with_standard_errors():
    rng = np.random.default_rng(1)
    e = np.linspace(0.05, 1.5, 31)
    nu = 0.30 + 0.06 * e + rng.normal(0, 0.003, e.size)
    curve = PoissonCurve.fit(e, nu, degree=1)
    se = curve.stderr
    # the fitted coefficients lie within 4 standard errors of the truth
    assert abs(curve.coefficients[0] - 0.30) < 4 * se[0]
    assert abs(curve.coefficients[1] - 0.06) < 4 * se[1]
    assert curve.strain_range == (0.05, 1.5) and curve.n == 31
    assert 0 < curve.standard_error(0.75) < 0.003


def test_fit_drops_nan_and_needs_points():
    curve = PoissonCurve.fit([0, 0.5, 1.0, 1.5], [np.nan, 0.33, 0.36, 0.39])
    assert_allclose(curve.coefficients, [0.30, 0.06], atol=1e-12)
    with pytest.raises(StretchcapError, match="at least 3"):
        PoissonCurve.fit([0, 0.5], [np.nan, 0.3])


def test_paper_curves():
    # the paper's reported ratios (Results): ν_w 0.30 → 0.39, ν_t 0.62 → 0.56 over 0–150 %
    assert_allclose(poisson.PAPER_NU_W([0, 1.5]), [0.30, 0.39], atol=1e-12)
    assert_allclose(poisson.PAPER_NU_T([0, 1.5]), [0.62, 0.56], atol=1e-12)
    # ν_w + ν_t ≈ 0.94 "in this case" (Results): 0.92–0.95 over the range
    total = poisson.PAPER_NU_W(np.linspace(0, 1.5, 7)) + poisson.PAPER_NU_T(np.linspace(0, 1.5, 7))
    assert np.all(np.abs(total - 0.94) < 0.025)


def test_curve_round_trips_through_dict():
    curve = PoissonCurve.fit([0.1, 0.5, 1.0, 1.5], [0.31, 0.33, 0.36, 0.39])
    again = PoissonCurve.from_dict(curve.to_dict())
    assert again.coefficients == curve.coefficients
    assert_allclose(again.covariance, curve.covariance)


def test_average_samples_on_a_grid():
    grid = np.linspace(0, 1.5, 4)
    a = (np.array([0, 1.5]), np.array([0.30, 0.39]))
    b = (np.array([0, 1.0]), np.array([0.32, 0.38]))
    df = poisson.average_samples([a, b], grid)
    assert list(df.columns) == ["strain", "mean", "std", "n"]
    assert list(df["n"]) == [2, 2, 2, 1]
    assert_allclose(df["mean"][0], 0.31)
    assert_allclose(df["std"][0], np.std([0.30, 0.32], ddof=1))
    assert np.isnan(df["std"].iloc[-1])


def test_rule_of_mixtures_interpolates_in_volume_fraction():
    a = PoissonCurve((0.30, 0.06))
    b = PoissonCurve((0.34, 0.06))
    # φ = t/(t + 2 te): 0.6/(1.0) and 1.1/(1.5); halfway in φ gives the mean coefficients
    phi_mid = (0.6 + 1.1 / 1.5) / 2
    t_mid = 2 * 0.2 * phi_mid / (1 - phi_mid)
    mid = poisson.rule_of_mixtures(t_mid, 0.2, [(0.6, 0.2, a), (1.1, 0.2, b)])
    assert mid.coefficients == pytest.approx((0.32, 0.06))


def test_rule_of_mixtures_with_one_thickness_returns_that_curve_and_refuses_none():
    a = PoissonCurve((0.30, 0.06))
    assert poisson.rule_of_mixtures(0.36, 0.2, [(0.6, 0.2, a), (0.6, 0.2, a)]) is a
    with pytest.raises(StretchcapError, match="no measured design"):
        poisson.rule_of_mixtures(0.36, 0.2, [])


# --- the gauge's uncertainty carried into ν --------------------------------------------------------


@pytest.mark.parametrize("definition", ["hencky", "cauchy"])
def test_ratio_uncertainty_matches_monte_carlo_and_finite_differences(definition):
    """First-order u(ν) from u(w) and u(w₀) (issue 12 item 3), checked two ways on synthetic
    widths: against central finite differences of ν itself (to 1e-6 relative, the
    differences' truncation error), and against the standard deviation of ν over 200 000
    draws of normal w and w₀ (to 1 %: the Monte Carlo spread is 0.16 %, the first-order
    error at u/w ≤ 0.4 % far below that)."""
    rng = np.random.default_rng(7)
    strain = np.array([0.1, 0.5, 1.0, 1.5])
    w0, u0 = 10.0, 0.02
    w = w0 * poisson.lateral_stretch(0.32, strain, "hencky")
    uw = np.array([0.01, 0.015, 0.02, 0.03])
    u = poisson.ratio_uncertainty(strain, w, uw, w0, u0, definition)
    nu = poisson.hencky if definition == "hencky" else poisson.cauchy

    def ratio(width, ref):
        return nu(strain, width / ref - 1.0)

    h = 1e-6
    d_w = (ratio(w + h, w0) - ratio(w - h, w0)) / (2 * h)
    d_w0 = (ratio(w, w0 + h) - ratio(w, w0 - h)) / (2 * h)
    assert_allclose(u, np.hypot(d_w * uw, d_w0 * u0), rtol=1e-6)
    draws = 200_000
    ws = w + uw * rng.standard_normal((draws, strain.size))
    refs = w0 + u0 * rng.standard_normal((draws, 1))
    assert_allclose(
        u, np.std(nu(np.broadcast_to(strain, ws.shape), ws / refs - 1.0), axis=0), rtol=0.01
    )
    assert np.isnan(poisson.ratio_uncertainty(0.0, w0, 0.01, w0, u0, definition))
    assert isinstance(poisson.ratio_uncertainty(0.5, 9.0, 0.01, w0, u0, definition), float)


def test_ratio_spread_is_half_the_range_of_nu_over_the_readings():
    """Three readings of the lateral strain at ε = 0.5: Hencky ν = −ln(1 + e)/ln 1.5 of each,
    half their range; a NaN reading is left out, and one reading gives no range."""
    from stretchcap.poisson import ratio_spread

    readings = np.array([[-0.10, -0.12, -0.11], [-0.05, np.nan, -0.04], [-0.2, np.nan, np.nan]])
    got = ratio_spread([0.5, 0.5, 0.5], readings, "hencky")
    nu = -np.log1p(readings[:2]) / np.log(1.5)
    expected = [0.5 * np.ptp(nu[0]), 0.5 * abs(nu[1, 0] - nu[1, 2])]
    np.testing.assert_allclose(got[:2], expected, rtol=1e-12)
    assert np.isnan(got[2])
    cauchy_got = ratio_spread([0.5], [[-0.10, -0.12]], "cauchy")
    np.testing.assert_allclose(cauchy_got, [0.5 * 0.02 / 0.5], rtol=1e-12)
    with pytest.raises(StretchcapError, match="definition"):
        ratio_spread([0.5], [[-0.1, -0.2]], "green")
