"""Tests of stretchcap.measurement: tab subtraction, series RC conversion, the linear fit."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.measurement import (
    detect_sag,
    impossible_capacitance_steps,
    impossible_extension_steps,
    linear_capacitance_fit,
    rc_nonlinearity_onset,
    series_capacitance,
    series_capacitance_from_rp,
    subtract_tabs,
)

# the standard sensor of DESIGN.md: 100 × 10 mm active, two 15 mm tabs of 10 mm width
ACTIVE = 0.100 * 0.010
TABS = 2 * 0.015 * 0.010


@pytest.mark.parametrize("kind", [float, np.asarray, pd.Series])
def test_subtract_tabs_types_and_eq_m1(kind):
    c = kind([65e-12, 80e-12]) if kind is not float else 65e-12
    at_rest = 65e-12
    out = subtract_tabs(c, TABS, ACTIVE, c_total_at_rest=at_rest)
    share = at_rest * TABS / (TABS + ACTIVE)  # Eq (M1): 15 pF of 65 pF sit in the tabs
    assert_allclose(share, 15e-12)
    assert_allclose(np.asarray(out), np.asarray(c) - 15e-12)
    assert type(out) is (
        float if kind is float else (pd.Series if kind is pd.Series else np.ndarray)
    )


def test_subtract_tabs_defaults_to_first_value_and_errors():
    out = subtract_tabs(np.array([65e-12, 90e-12]), TABS, ACTIVE)
    assert_allclose(out, [50e-12, 75e-12])
    with pytest.raises(StretchcapError, match="c_total_at_rest"):
        subtract_tabs(65e-12, TABS, ACTIVE)
    with pytest.raises(StretchcapError, match="active_area"):
        subtract_tabs(65e-12, TABS, 0.0, 65e-12)


def test_series_capacitance_is_the_exact_rc_conversion():
    # a series R–C: Z = R + 1/(jωC); the meter's parallel model reads Cp = -Im(Y)/ω,
    # D = Re(Y)/(-Im(Y)) (Impedance Measurement Handbook, sec. 1) — build Y and convert back
    f, cs, rs = 400.0, 50e-12, 2e6
    w = 2 * np.pi * f
    y = 1 / (rs + 1 / (1j * w * cs))
    cp = y.imag / w
    d = y.real / y.imag
    rp = 1 / y.real
    assert cp < cs  # the sag: Cp reads low when Rs is large
    assert_allclose(series_capacitance(cp, d), cs, rtol=1e-12)
    assert_allclose(series_capacitance_from_rp(cp, rp, f), cs, rtol=1e-12)
    s = series_capacitance(pd.Series([cp]), pd.Series([d]))
    assert isinstance(s, pd.Series)
    with pytest.raises(StretchcapError, match="frequency"):
        series_capacitance_from_rp(cp, rp, 0.0)


def _ramp(seed: int):
    rng = np.random.default_rng(seed)
    strain = np.linspace(0, 1.5, 301)
    c = 50e-12 * (1 + 0.9 * strain) + rng.normal(0, 0.1e-12, strain.size)
    sag = c * (1 - 0.1 * np.clip(strain - 1.0, 0, None) ** 2 / 0.25)  # 10 % low at 150 %
    return strain, c, sag


def test_linear_fit_extrapolated_band():
    strain, _, sag = _ramp(1)
    fit = linear_capacitance_fit(strain, sag, fit_range=(0.0, 1.0))
    assert fit.n_points == 201 and fit.fit_range == (0.0, 1.0)
    # truth 50 pF and 0.9 gauge factor; noise 0.1 pF over 201 points: C0 within ~0.05 pF
    assert_allclose(fit.c0, 50e-12, atol=0.05e-12)
    assert_allclose(fit.gauge_factor, 0.9, atol=0.005)
    lo, hi = fit.confidence_band(1.5)
    assert lo < 50e-12 * (1 + 0.9 * 1.5) < hi  # the extrapolated band holds the true line
    plo, phi = fit.prediction_band(1.5)
    assert plo < lo and phi > hi


def test_detect_sag():
    strain, clean, sag = _ramp(2)
    fit = linear_capacitance_fit(strain, sag)
    found = detect_sag(strain, sag, fit)
    # 0.1·((ε−1)/0.5)² of 50·(1+0.9ε) pF exceeds the ≈ 0.26 pF 99 % band from ε ≈ 1.04 on
    assert 1.0 < found.onset_strain < 1.15
    assert np.isnan(detect_sag(strain, clean, linear_capacitance_fit(strain, clean)).onset_strain)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fit_range": (1.0, 0.5)}, "need low < high"),
        ({"fit_range": (2.0, 3.0)}, "0 finite points"),
    ],
)
def test_linear_fit_errors(kwargs, match):
    strain, c, _ = _ramp(3)
    with pytest.raises(StretchcapError, match=match):
        linear_capacitance_fit(strain, c, **kwargs)


# ---------------------------------------------------------------------------------------------
# where the electrode resistance starts to bend the reading (fit_range = "auto")


def _cp_d(resistance_per_unit: float, tan_delta: float = 0.002, seed: int = 0):
    """A Cp-D log of a curved C_s(ε) (C ∝ λ^1.06, the geometry's own curvature) behind an
    electrode resistance R(ε) = R0 exp(3.5 ε) (the series circuit: D = tan δ + ωRC_s,
    Cp = C_s/(1 + D²), Keysight handbook [1] of stretchcap.measurement), with 0.03 pF noise."""
    rng = np.random.default_rng(seed)
    strain = np.linspace(0.0, 1.5, 3001)
    cs = 60e-12 * (1.0 + strain) ** 1.06
    d = tan_delta + 2 * np.pi * 400.0 * resistance_per_unit * np.exp(3.5 * strain) * cs
    noise = 0.03e-12
    cp = cs / (1.0 + d**2) + rng.normal(0.0, noise, strain.size)
    return strain, cp, series_capacitance(cp, d), cs, d, noise


def test_rc_onset_where_the_known_resistance_reaches_n_sigma():
    strain, cp, corrected, cs, d, noise = _cp_d(2e3)
    found = rc_nonlinearity_onset(strain, cp, corrected, n_sigma=3.0)
    assert found.scatter == pytest.approx(noise, rel=0.1)  # the noise put in, ± 10 %
    effect = cs * d**2 / (1.0 + d**2)  # C_s − C_p of the known resistance, noise-free
    low = strain <= 0.2
    line = np.polyval(np.polyfit(strain[low], effect[low], 1), strain)
    expected = strain[np.argmax(effect - line > 3.0 * found.scatter)]
    # C_s − C_p = Cp D² carries the meter's noise times D² only, so the run of five readings
    # starts where the known resistance's residual crosses n σ, to within a few readings
    assert 0.9 < expected < 1.2
    assert found.onset_strain == pytest.approx(expected, abs=0.01)
    higher = rc_nonlinearity_onset(strain, cp, corrected, n_sigma=6.0)
    assert higher.onset_strain > found.onset_strain  # n stated, and it counts


@pytest.mark.parametrize("tan_delta", [0.002, 0.05])
def test_rc_onset_none_without_resistance_or_correction(tan_delta):
    # zero resistance: a constant loss only scales C, the geometry's curvature cancels
    strain, cp, corrected, *_ = _cp_d(0.0, tan_delta=tan_delta)
    assert np.isnan(rc_nonlinearity_onset(strain, cp, corrected).onset_strain)
    # a large resistance but no D to correct with: nothing to see
    strain, cp, _, *_ = _cp_d(2e3, tan_delta=tan_delta)
    assert np.isnan(rc_nonlinearity_onset(strain, cp, cp).onset_strain)


def test_rc_onset_order_free_and_refusals():
    strain, cp, corrected, *_ = _cp_d(2e3)
    order = np.random.default_rng(1).permutation(strain.size)
    shuffled = rc_nonlinearity_onset(strain[order], cp[order], corrected[order])
    assert shuffled.onset_strain == rc_nonlinearity_onset(strain, cp, corrected).onset_strain
    with pytest.raises(StretchcapError, match="lengths"):
        rc_nonlinearity_onset(strain, cp[:-1], corrected)
    with pytest.raises(StretchcapError, match="n_sigma"):
        rc_nonlinearity_onset(strain, cp, corrected, n_sigma=0)
    with pytest.raises(StretchcapError, match="need at least 3"):
        rc_nonlinearity_onset(strain + 0.5, cp, corrected)


def _direct_steps(v, t, window, limit):
    """The docstring's rule read literally: SciPy's running median over the finite readings,
    abs(v − median) > limit(abs(median), half span), at every reading."""
    import scipy.ndimage

    out = np.zeros(v.size, dtype=bool)
    idx = np.flatnonzero(np.isfinite(v) & np.isfinite(t))
    if idx.size < window:
        return out
    vf, tf = v[idx], t[idx]
    med = scipy.ndimage.median_filter(vf, size=window, mode="nearest")
    h = window // 2
    lo, hi = (
        np.clip(np.arange(idx.size) - h, 0, None),
        np.clip(np.arange(idx.size) + h, None, idx.size - 1),
    )
    half = 0.5 * (tf[hi] - tf[lo])
    out[idx] = np.abs(vf - med) > limit(np.abs(med), half)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_impossible_steps_match_a_running_median_everywhere(seed):
    # the readers only take the median where a reading could be far from it: the result is
    # that of SciPy's median filter over the whole log, for smooth logs, noisy ones, NaN,
    # repeated times, negative values and spikes of every size
    rng = np.random.default_rng(seed)
    GF, MARGIN = paper.MAX_GAUGE_FACTOR, paper.STEP_MARGIN  # noqa: N806
    n = 3000
    t = np.cumsum(rng.choice([0.0, 0.01, 0.02, 0.5], size=n, p=[0.02, 0.5, 0.46, 0.02]))
    scale = [50e-12, 1e-3, -2.0][seed % 3]
    v = scale * (1 + 0.3 * np.sin(t / 7)) + rng.normal(0, abs(scale) * 10.0 ** -(seed % 4 + 1), n)
    hits = rng.integers(0, n, 40)
    v[hits] *= rng.choice([10.0, 0.1, -1.0, 1.001], hits.size)
    v[rng.random(n) < 0.03] = np.nan
    for window in (3, 5, 7):
        for rate in (0.01, 1.0):
            got = impossible_capacitance_steps(v, t, rate, window=window)
            want = _direct_steps(v, t, window, lambda m, s, r=rate: m * GF * r * s * MARGIN)
            assert np.array_equal(got, want)
        got = impossible_extension_steps(v, t, abs(scale), window=window)
        want = _direct_steps(v, t, window, lambda m, s: abs(scale) * s * MARGIN)
        assert np.array_equal(got, want)
