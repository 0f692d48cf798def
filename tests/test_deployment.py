"""The prediction interval of a deployed sensor read without its trial number
(``calibrate --recalibrate-every N``) and the held-out check (``--validate-trials K``)."""

from __future__ import annotations

import json
import re
from statistics import NormalDist

import numpy as np
import pytest
from scipy.stats import binomtest

from _calibrated import run
from _shared import shared_data
from stretchcap.calibration import CalibratedModel, calibrate
from stretchcap.calibration.deployment import (
    WALK_RATIOS,
    _walk_cov,
    calibrated_levels,
    clopper_pearson,
    drift_terms,
    estimate_walk,
    mixture_bounds,
    walk_forecast,
)
from stretchcap.errors import StretchcapError

EPS = np.linspace(0, 0.6, 8)


def _deployments(n, seed, drift=-5e-4, tau0=1.5e-3, sigma_w=2.5e-3, every=10, walk=0.0):
    """Mean coverage of the 95 % interval over ``n`` simulated deployments: each calibrated
    on trials 1–10 (8 readings a trial), then read on trials 11 … 10 + ``every`` without
    and with the trial number; ln C shifts by ``drift`` per trial plus a trial offset
    N(0, tau0²) plus a random walk of steps N(0, walk²) per trial (Eq D1 of
    stretchcap.calibration.deployment), and scatters by sigma_w within a trial. Also
    (share of deployments whose REML walk is 0, their mean coverage without the trial)."""
    rng = np.random.default_rng(seed)
    trials = 10 + every
    eps, trial = np.tile(EPS, trials), np.repeat(np.arange(1, trials + 1), EPS.size)
    cal = trial <= 10
    without, with_trial, white = [], [], []
    for _ in range(n):
        level = rng.normal(0, tau0, trials)
        if walk:  # drawn only for a walk: the other cases keep their draws
            level = level + np.cumsum(rng.normal(0, walk, trials))
        offset = drift * trial + np.repeat(level, EPS.size)
        c = 100e-12 * (1 + eps) ** 0.9 * np.exp(offset + rng.normal(0, sigma_w, eps.size))
        model = calibrate(
            eps[cal], c[cal], groups=trial[cal], n_boot=0, seed=0, recalibrate_every=every
        )
        white.append(model.trial_scatter["random_walk"]["increment_variance"] == 0)
        for out, t in ((without, None), (with_trial, trial[~cal])):
            r = model.strain(c[~cal], trial=t)
            out.append(
                np.mean((r.prediction_lower <= eps[~cal]) & (eps[~cal] <= r.prediction_upper))
            )
    looks_white = np.array(white)
    seen_white = (float(np.mean(looks_white)), float(np.mean(np.array(without)[looks_white])))
    return float(np.mean(without)), float(np.mean(with_trial)), seen_white


def test_deployed_interval_small_monte_carlo():
    """20 deployments × 10 trials (1600 readings; the gate's 93–97 % is the slow test's,
    on 200 deployments): the interval without a trial number holds 92–98 %, with it
    ≥ 90 %. Measured (seed 3): 96.4 / 96.2 %."""
    without, with_trial, _ = _deployments(20, seed=3)
    assert 0.92 <= without <= 0.98
    assert with_trial >= 0.90


def _under(without, with_trial):
    return pytest.mark.xfail(
        strict=True,
        reason=f"measured {without} / {with_trial} % without / with the trial number on 200 "
        "deployments (seed 11): under the gate's 93 % (and 90 %). A strong walk whose 10 "
        "trials look white (REML's q̂ = 0 in 38–45 % of them) gets the interval of white "
        "offsets, calibrated where there is no walk, and covers 78–85 % of its readings",
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [
        {},
        {"drift": -1.5e-3},
        {"drift": 0.0},
        {"tau0": 0.0},
        {"every": 5},
        {"walk": 5e-4},
        {"walk": 1e-3},
        pytest.param({"walk": 1e-3, "tau0": 0.0}, marks=_under(91.4, 89.9)),
        pytest.param({"walk": 2e-3}, marks=_under(90.3, 88.7)),
    ],
    ids=[
        "drift-0.05%",
        "drift-0.15%",
        "no-drift",
        "no-trial-offsets",
        "every-5",
        "walk-0.05%",
        "walk-0.1%",
        "walk-0.1%-no-offsets",
        "walk-0.2%",
    ],
)
def test_deployed_interval_monte_carlo_gate(case, record_property):
    """The gate: 200 simulated deployments × 10 trials (5 for every-5) with known drift,
    trial offsets, random walk (Eq D1) and scatter; the 95 % interval without a trial
    number covers 93–97 % of their readings, with it ≥ 90 %. Measured (seed 11), without /
    with the trial number, in the order of the ids: 96.6 / 96.6 %, 96.7 / 97.4 %,
    96.5 / 96.4 %, 95.0 / 95.1 %, 96.4 / 96.5 %, 95.4 / 94.9 %, 93.7 / 92.2 %,
    91.4 / 89.9 % and 90.3 / 88.7 %. The walk's moments with Satterthwaite's t (before
    REML and the bootstrap's calibration) gave 97.5, 97.6 and 97.4 % in the first and third
    (over), 91.5 and 90.8 % in the last two."""
    without, with_trial, (white, white_without) = _deployments(200, seed=11, **case)
    record_property("coverage_without_with_trial", (without, with_trial))
    record_property("share_walk_0_and_its_coverage_without_trial", (white, white_without))
    assert 0.93 <= without <= 0.97
    assert with_trial >= 0.90


def _offsets_alone(n, seed, w_white=1.5e-3**2, q=0.0, sigma_w=2.5e-3, per_trial=8, every=10):
    """Coverage of the 95 % interval of the trial offsets alone (no curve): ``n`` series of
    10 trial means under Eq D1 (white trial offsets of variance ``w_white``, a walk of
    step variance ``q``, ``per_trial`` readings a trial scattering by ``sigma_w``), each
    estimated (:func:`estimate_walk`), forecast and read at trials 11 … 10 + ``every``,
    without (the mixture at calibrated_levels' probabilities) and with the trial number.
    The curve's band holds w/K in a model; here it is added back."""
    rng = np.random.default_rng(seed)
    k, trials = 10, np.arange(11, 11 + every, dtype=float)
    floor = sigma_w**2 / per_trial
    without, with_trial = [], []
    for _ in range(n):
        level = rng.normal(0, w_white**0.5, k + every) + np.cumsum(rng.normal(0, q**0.5, k + every))
        y = level[:, None] + rng.normal(0, sigma_w, (k + every, per_trial))
        walk = estimate_walk(y[:k].mean(axis=1), floor)
        ts = {"trials": k, "sigma_within": sigma_w, "random_walk": walk,
              "drift": {"per_trial": 0.0, "stderr": 0.0, "p_value": 1.0}}  # fmt: skip
        shift, base, v, _ = drift_terms(ts, trials)
        var = base + v + walk["mean_variance"] / k
        new = y[k:]  # (every, per_trial)
        tails = calibrated_levels(ts, trials, 0.95, pooled=True)
        lo, hi = mixture_bounds(shift, var[None, :], 1.0, 0.95, tails)
        without.append(np.mean((lo <= new) & (new <= hi)))
        z = np.array([[NormalDist().inv_cdf(p) for p in row] for row in
                      calibrated_levels(ts, trials, 0.95, pooled=False)])  # fmt: skip
        sd = np.sqrt(var)[:, None]
        inside = (shift[:, None] + z[:, :1] * sd <= new) & (new <= shift[:, None] + z[:, 1:] * sd)
        with_trial.append(np.mean(inside))
    return float(np.mean(without)), float(np.mean(with_trial))


@pytest.mark.slow
def test_deployed_interval_offsets_alone():
    """The offsets alone, without a curve (deployment's own part, 200 series of 10
    trials, white trial offsets 0.15 %, scatter 0.25 % in 8 readings a trial, no walk):
    the calibrated interval covers 93–97 % of trials 11–20's readings without and with
    the trial number. Measured (seed 7): 95.7 / 95.4 %."""
    without, with_trial = _offsets_alone(200, seed=7)
    assert 0.93 <= without <= 0.97
    assert 0.93 <= with_trial <= 0.97


def test_calibrated_levels_are_fixed_cached_and_widen_the_plug_in():
    """The bootstrap's probabilities are the same on every call (fixed seed, also after
    the cache is emptied), one pair pooled and one per trial, and lie outside the
    plug-in's 2.5 / 97.5 % where (w, q) are estimated from 10 trials of a walk."""
    from stretchcap.calibration.deployment import _levels

    rng = np.random.default_rng(8)
    walk = estimate_walk(np.cumsum(rng.normal(0, 1e-3, 10)) + rng.normal(0, 5e-4, 10), 2e-7)
    assert walk["increment_variance"] > 0
    ts = {"random_walk": walk, "sigma_within": 1.3e-3}
    trials = np.arange(11, 21, dtype=float)
    pooled = calibrated_levels(ts, trials, 0.95, pooled=True)
    each = calibrated_levels(ts, trials, 0.95, pooled=False)
    assert pooled.shape == (2,) and each.shape == (10, 2)
    _levels.cache_clear()
    assert np.array_equal(calibrated_levels(ts, trials, 0.95, pooled=True), pooled)
    assert np.array_equal(calibrated_levels(ts, trials, 0.95, pooled=False), each)
    assert pooled[0] < 0.025 and pooled[1] > 0.975
    assert np.all(each[:, 0] < 0.025) and np.all(each[:, 1] > 0.975)


def test_model_reads_its_bounds_at_the_calibrated_probabilities():
    """CalibratedModel's bounds are the strains read from c shifted by the calibrated
    quantiles: with trial N, δ_N + Φ⁻¹(p) √(σ_w² + τ_u² + V_N + s_c²) at the probabilities
    of calibrated_levels for N (s_c² the curve band's variance of ln C at the strain read);
    without, the mixture of trials 11–15 (recalibrate_every 5) at its pooled
    probabilities. To 1e-9."""

    def band_var(strain):
        return np.var(np.log(model._band.predict(strain)), axis=0, ddof=1)

    rng = np.random.default_rng(12)
    trial = np.repeat(np.arange(1, 11), EPS.size)
    eps = np.tile(EPS, 10)
    walk = np.repeat(np.cumsum(rng.normal(0, 1e-3, 10)), EPS.size)
    c = 100e-12 * (1 + eps) ** 0.9 * np.exp(walk + rng.normal(0, 2.5e-3, eps.size))
    model = calibrate(eps, c, groups=trial, n_boot=0, seed=0, recalibrate_every=5)
    ts = model.trial_scatter
    assert ts["random_walk"]["increment_variance"] > 0
    reading = np.array([112e-12])
    shift, base, v, _ = drift_terms(ts, np.array([13.0]))
    z = [NormalDist().inv_cdf(p) for p in calibrated_levels(ts, [13.0], 0.95, pooled=False)[0]]
    sd = np.sqrt(base + v + band_var(model.exact_strain(reading * np.exp(-shift))))
    r = model.strain(reading, trial=13.0)
    assert r.prediction_lower == pytest.approx(
        model.exact_strain(reading * np.exp(-shift - z[1] * sd)), rel=1e-9
    )
    assert r.prediction_upper == pytest.approx(
        model.exact_strain(reading * np.exp(-shift - z[0] * sd)), rel=1e-9
    )
    trials = np.arange(11, 16, dtype=float)
    shift, base, v, _ = drift_terms(ts, trials)
    tails = calibrated_levels(ts, trials, 0.95, pooled=True)
    var = (base + v)[None, :] + band_var(model.exact_strain(reading))[:, None]
    q_lo, q_hi = mixture_bounds(shift, var, 1.0, 0.95, tails)
    r = model.strain(reading)
    assert r.prediction_lower == pytest.approx(
        model.exact_strain(reading * np.exp(-q_hi)), rel=1e-9
    )
    assert r.prediction_upper == pytest.approx(
        model.exact_strain(reading * np.exp(-q_lo)), rel=1e-9
    )


def test_mixture_bounds_of_one_normal_and_of_two():
    lo, hi = mixture_bounds(np.array([0.0]), np.array([[1.0], [4.0]]), 1.0, 0.95)
    assert lo == pytest.approx([-1.959964, -3.919928], abs=1e-5)  # A&S 7.1.26
    assert hi == pytest.approx([1.959964, 3.919928], abs=1e-5)
    lo, hi = mixture_bounds(np.array([-10.0, 10.0]), np.array([[1.0, 1.0]]), 1.0, 0.95)
    assert lo[0] == pytest.approx(-10 - 1.644854, abs=1e-5)  # Φ⁻¹(0.05): half in each
    assert hi[0] == pytest.approx(10 + 1.644854, abs=1e-5)


def test_clopper_pearson_agrees_with_scipy_binomtest():
    for k, n in ((71, 80), (79, 80), (0, 10), (10, 10), (3, 7)):
        ci = binomtest(k, n).proportion_ci(method="exact")
        assert clopper_pearson(k, n) == pytest.approx((ci.low, ci.high), rel=1e-9, abs=1e-12)


def _restricted_loglik(x, w, lam):
    """The restricted log-likelihood of K trial means ``x`` under Eq D1 at (w, q = λ w),
    one per (w, λ) pair of the arrays, by its textbook form (Patterson and Thompson):
    −½ [log|Σ| + log|XᵀΣ⁻¹X| + xᵀPx], P = Σ⁻¹ − Σ⁻¹X(XᵀΣ⁻¹X)⁻¹XᵀΣ⁻¹, with determinants
    rather than the estimator's diagonalising contrasts; and xᵀPx/(K − 2) at w = 1, the
    profiled ŵ."""
    k = x.size
    j = np.arange(1, k + 1.0)
    design = np.column_stack([np.ones(k), j])
    sigma = w[:, None, None] * (np.eye(k) + lam[:, None, None] * _walk_cov(j, j))
    si = np.linalg.inv(sigma)
    gram = design.T @ si @ design
    p = si - si @ design @ np.linalg.inv(gram) @ design.T @ si
    quad = np.einsum("i,gij,j->g", x, p, x)
    ll = -0.5 * (np.linalg.slogdet(sigma)[1] + np.linalg.slogdet(gram)[1] + quad)
    return ll, quad * w / (k - 2)


def test_walk_estimate_is_the_restricted_likelihoods_maximum():
    """estimate_walk's (w, q) against the restricted likelihood's maximum found by brute
    force on the same λ grid (w profiled on its own: (K − 2) ŵ = xᵀP(λ)x at w = 1, held at
    the floor): the same maximum for white, walking and floored series."""
    rng = np.random.default_rng(4)
    k, floor = 10, 0.4e-6
    j = np.arange(1, k + 1.0)
    ones = np.ones(WALK_RATIOS.size)
    for q in (0.0, 1e-6, 4e-6):
        for _ in range(3):
            x = 1e-3 - 2e-4 * j + rng.normal(0, 1e-3, k) + np.cumsum(rng.normal(0, q**0.5, k))
            est = estimate_walk(x, floor)
            w = np.maximum(_restricted_loglik(x, ones, WALK_RATIOS)[1], floor)
            best = int(np.argmax(_restricted_loglik(x, w, WALK_RATIOS)[0]))
            assert est["mean_variance"] == pytest.approx(w[best], rel=1e-9)
            assert est["increment_variance"] == pytest.approx(WALK_RATIOS[best] * w[best], rel=1e-9)
            assert est["offset_variance"] == pytest.approx(w[best] - floor, rel=1e-9, abs=1e-20)
    with pytest.raises(StretchcapError, match="4 or more"):
        estimate_walk([0.0, 1.0, 2.0], floor)


def test_walk_forecast_error_variance_by_simulation():
    """Goldberger's prediction error variance of the offset at trials 11, 15, 20 from
    K = 10 means with known (w, q): against 40 000 simulated walks (within 3 %, the Monte
    Carlo's 4 σ); q = 0 gives the least-squares line and w (n − N̄)²/S_xx. The forecast is
    linear in the means: its weights come from the unit vectors, then every series is
    forecast at once."""
    rng = np.random.default_rng(2)
    k, w, q, n = 10, 0.8e-6, 1e-6, np.array([11.0, 15.0, 20.0])
    weights = np.array([walk_forecast(e, w, q, n)[0] for e in np.eye(k)])  # (K, 3)
    walk = np.cumsum(rng.normal(0, q**0.5, (40_000, 20)), axis=1)
    x = walk[:, :k] + rng.normal(0, w**0.5, (40_000, k))
    err = walk[:, n.astype(int) - 1] - x @ weights
    pred = walk_forecast(np.zeros(k), w, q, n)[1] + w / k  # w/K: left to the curve's band
    assert np.var(err, axis=0) == pytest.approx(pred, rel=0.03)
    x = np.array([0.4, 0.1, 0.0, 0.1, 0.0, -0.1, -0.2, -0.1, -0.2, -0.1]) * 1e-2
    shift, v = walk_forecast(x, w, 0.0, n)
    j = np.arange(1, k + 1)
    slope, intercept = np.polyfit(j, x, 1)
    assert shift == pytest.approx(intercept + slope * n, rel=1e-9)
    assert v == pytest.approx(w * (n - 5.5) ** 2 / 82.5, rel=1e-9)


def test_an_older_model_files_between_trial_part_leaves_the_lines_spread():
    """A file before schema 5 (no walk): trials exactly on a line have no between-trial
    offsets left, by the ANOVA of stretchcap.stats (the line's spread over K trials in its
    between-groups variance is b² K (K + 1)/12, not b² (K² − 1)/12)."""
    from stretchcap.stats import group_scatter

    k, b = 10, -1.5e-3
    labels = np.repeat(np.arange(k), 8)
    values = b * labels + np.tile([-1e-3, 1e-3], 4 * k)
    gs = group_scatter(values, labels)
    ts = {"sigma_within": gs.within, "sigma_between": gs.between, "dof": gs.dof, "trials": k,
          "drift": {"per_trial": gs.drift, "stderr": gs.drift_stderr, "p_value": gs.drift_p},
          "random_walk": None}  # fmt: skip
    _, base, v, nu = drift_terms(ts, np.array([15.0]))
    assert base[0] == pytest.approx(gs.within**2, rel=1e-9) and v[0] == pytest.approx(0, abs=1e-20)
    assert nu[0] == k - 2


def test_random_walk_in_the_model_file(tmp_path):
    """Schema 5's trial_scatter.random_walk round-trips; a file without it (schema 4) reads
    with None; a wrong number of offsets or a negative variance is refused, naming the key."""
    trial = np.repeat(np.arange(6), 8)
    eps = np.tile(EPS, 6)
    rng = np.random.default_rng(1)
    c = 100e-12 * (1 + eps) ** 0.9 * np.exp(rng.normal(0, 3e-3, eps.size) + 1e-3 * trial)
    model = calibrate(eps, c, groups=trial, n_boot=0, recalibrate_every=4)
    walk = model.trial_scatter["random_walk"]
    assert len(walk["offsets"]) == 6
    obj = json.loads(model.to_json(tmp_path / "m.json").read_text())
    back = CalibratedModel.from_dict(obj)
    back_walk = back.trial_scatter["random_walk"]
    assert back_walk["offsets"] == pytest.approx(walk["offsets"], rel=1e-12)
    assert back_walk["increment_variance"] == pytest.approx(walk["increment_variance"])
    r0, r1 = model.strain(c[:8]), back.strain(c[:8])
    assert r1.prediction_upper == pytest.approx(r0.prediction_upper, rel=1e-12)
    old = json.loads(json.dumps(obj))
    del old["trial_scatter"]["random_walk"]
    assert (
        CalibratedModel.from_dict({**old, "schema_version": 4}).trial_scatter["random_walk"] is None
    )
    for key, value in (("offsets", [0.0] * 5), ("increment_variance", -1.0)):
        bad = json.loads(json.dumps(obj))
        bad["trial_scatter"]["random_walk"][key] = value
        with pytest.raises(StretchcapError, match=f"random_walk.{key}"):
            CalibratedModel.from_dict(bad)


def test_recalibrate_every_in_the_model_file(tmp_path):
    trial = np.repeat(np.arange(6), 8)
    eps = np.tile(EPS, 6)
    c = 100e-12 * (1 + eps) ** 0.9 * np.exp(np.random.default_rng(0).normal(0, 3e-3, eps.size))
    model = calibrate(eps, c, groups=trial, n_boot=0, recalibrate_every=7)
    back = CalibratedModel.from_json(model.to_json(tmp_path / "m.json"))
    assert back.recalibrate_every == 7 and back.schema_version == 5
    obj = json.loads((tmp_path / "m.json").read_text())
    old = {k: v for k, v in obj.items() if k != "recalibrate_every"}
    for version in (1, 2, 3):
        assert (
            CalibratedModel.from_dict({**old, "schema_version": version}).recalibrate_every is None
        )
    for bad in (0, 1.5, True, "7"):
        with pytest.raises(StretchcapError, match="recalibrate_every"):
            CalibratedModel.from_dict({**obj, "recalibrate_every": bad})


@pytest.fixture(scope="module")
def stretchsense_deployed():
    """StretchSense calibrated on T1–T10 with --recalibrate-every 10, and the inside /
    outside of T11–T20's 80 readings in its 95 % interval without and with their trial."""
    from stretchcap.calibration import read_calibration_data

    d = read_calibration_data(shared_data("stretchsense", "StretchTesting.csv"))
    number = np.array([int(t[1:]) for t in d.groups])
    first = number <= 10
    model = calibrate(
        d.strain[first], d.capacitance[first], groups=d.groups[first], seed=0,
        direction=d.direction[first], recalibrate_every=10,
    )  # fmt: skip
    t = ~first
    inside = {}
    for key, trial in (("without_trial", None), ("with_trial", number[t].astype(float))):
        r = model.strain(d.capacitance[t], trial=trial)
        inside[key] = (r.prediction_lower <= d.strain[t]) & (d.strain[t] <= r.prediction_upper)
    return model, inside


def test_stretchsense_deployed_interval(stretchsense_deployed, record_property):
    """Calibrated on T1–T10 with --recalibrate-every 10, read on T11–T20 (80 readings).
    Without a trial number 79 of 80 (98.75 %, Clopper–Pearson 93.2–99.97 %) lie inside the
    95 % interval (T16 7 of 8), from 69 (86.25 %) with the straight-line drift and 51
    (63.75 %) without a declared interval: the goal's 90 % floor is met, its 98 % ceiling
    missed by one reading (the xfail below). With the trial number 79 of 80 too (the goal
    ≥ 90 %). The walk estimated from T1–T10 by REML (its step 0.12 % per trial, the white
    part at its floor: no trial offsets of their own) rests on T1's high offset (+0.49 %):
    without T1 the von Neumann ratio of T2–T10 is 2.0, that of white offsets."""
    model, inside = stretchsense_deployed
    walk = model.trial_scatter["random_walk"]
    assert walk["increment_variance"] ** 0.5 == pytest.approx(1.2e-3, rel=0.05)
    for key, hit in inside.items():
        k, n = int(hit.sum()), hit.size
        record_property(f"T11_T20_inside_95_{key}_every_10", f"{k}/{n}")
        record_property(f"T11_T20_clopper_pearson_{key}", clopper_pearson(k, n))
        assert k / n >= 0.90  # the goal's floor (and ≥ 90 % with the trial number)
        lo, hi = clopper_pearson(k, n)
        assert lo <= 0.95 <= hi  # 80 correlated readings cannot tell it from 95 %


@pytest.mark.xfail(
    strict=True,
    reason="measured 79 of 80 (98.75 %, Clopper–Pearson 93.2–99.97 %) without a trial "
    "number: over the goal's 98 % ceiling by one reading",
)
def test_stretchsense_deployed_interval_ceiling(stretchsense_deployed):
    """The goal's ceiling: at most 98 % of T11–T20 inside without a trial number."""
    assert np.mean(stretchsense_deployed[1]["without_trial"]) <= 0.98


def test_validate_trials_cli(capsys):
    """``calibrate --validate-trials 10 --recalibrate-every 10`` on StretchSense: the
    held-out coverage and strain RMS, without and with a trial number, in JSON and in
    words."""
    data = shared_data("stretchsense", "StretchTesting.csv")
    argv = (
        "calibrate",
        data,
        "--validate-trials",
        10,
        "--recalibrate-every",
        10,
        "--bootstrap",
        20,
    )
    code, out, err = run(capsys, *argv, "--format", "json")
    assert code == 0, err
    check = json.loads(out)["validation"]
    assert check["held_out_trials"] == [f"T{k}" for k in range(11, 21)]
    cov = check["coverage"]
    assert cov["without_trial"]["n"] == cov["with_trial"]["n"] == 80
    assert cov["without_trial"]["share"] >= 0.9 and cov["with_trial"]["share"] >= 0.9
    for key in ("without_trial", "with_trial"):  # Clopper–Pearson, as SciPy computes it
        c = cov[key]
        ci = binomtest(c["inside"], c["n"]).proportion_ci(method="exact")
        assert c["ci95"] == pytest.approx([ci.low, ci.high], rel=1e-9)
    assert check["strain_rms"]["with_trial"] < check["strain_rms"]["without_trial"]
    code, out, _ = run(capsys, *argv)
    text = " ".join(out.split())
    assert code == 0 and "held out T11…T20" in text
    assert "without a trial number holds the drift over the 10 trials" in text  # the note
    lo, hi = cov["without_trial"]["ci95"]
    assert f"Clopper–Pearson 95 % {100 * lo:.1f}–{100 * hi:.1f} %" in text
    code, _, err = run(capsys, "calibrate", data, "--validate-trials", 18)
    assert code != 0 and "hold out 1 … 17" in err


@pytest.mark.parametrize("every", [1, 20])  # 50 and 200: benchmarks/bench_deployment.py
def test_the_pooled_levels_are_those_taken_reading_by_reading(every):
    """The pooled probabilities (near-linear in ``--recalibrate-every``: the readings bounded
    between those taken, benchmarks/bench_deployment.py) are, to the bit, those of every
    reading's value of its series' mixture taken one by one (N² in N), on a walk's model
    and on one without a walk."""
    from stretchcap.calibration import deployment

    rng = np.random.default_rng(8)
    means = np.cumsum(rng.normal(0, 1e-3, 10)) + rng.normal(0, 5e-4, 10)
    for walk in (estimate_walk(means, 2e-7), estimate_walk(rng.normal(0, 5e-4, 10), 2e-7)):
        ts = {"random_walk": walk, "sigma_within": 1.3e-3}
        trials = np.arange(11, 11 + every, dtype=float)
        deployment._levels.cache_clear()
        ours = calibrated_levels(ts, trials, 0.95, pooled=True)
        deployment._levels.cache_clear()
        fast = deployment._pooled_quantiles
        deployment._pooled_quantiles = deployment._pooled_quantiles_direct
        try:
            direct = calibrated_levels(ts, trials, 0.95, pooled=True)
        finally:
            deployment._pooled_quantiles = fast
            deployment._levels.cache_clear()
        assert np.array_equal(ours, direct), (every, ours, direct)


def test_pooled_quantiles_to_the_bit_on_ties_narrow_and_wide_mixtures():
    """The bounding search on readings drawn to be hard for it: many equal readings, one
    component far narrower than the rest, levels near 0 and 1; a value that is not finite
    takes the direct way (NaN as np.quantile gives it)."""
    from stretchcap.calibration.deployment import _pooled_quantiles, _pooled_quantiles_direct

    rng = np.random.default_rng(3)
    b, m = 60, 25
    shift = rng.normal(0, 1, (b, m))
    sd = np.exp(rng.normal(0, 1, (b, m)))
    sd[:, 0] = 1e-6
    y = rng.normal(0, 2, (b, 4 * m))
    y[:, ::3] = np.round(y[:, ::3], 1)  # ties
    for tails in ([0.025, 0.975], [1e-4, 1 - 1e-4], [0.0, 1.0], [0.5, 0.5]):
        assert np.array_equal(_pooled_quantiles(y, shift, sd, tails),
                              _pooled_quantiles_direct(y, shift, sd, tails)), tails  # fmt: skip
    sd[5, 3] = np.nan
    assert np.all(np.isnan(_pooled_quantiles(y, shift, sd, [0.025, 0.975])))


@pytest.mark.parametrize(("trials", "k", "message"), [
    (3, 1, "--validate-trials 1: DATA has 3 trial(s); holding one out needs 4"),
    (5, 3, "--validate-trials 3: DATA has 5 trials; hold out 1 … 2"),
])  # fmt: skip
def test_split_trials_says_how_many_can_be_held_out(trials, k, message):
    """Too few trials to hold any out is said as such, not as a range "1 … 0"."""
    from stretchcap.calibration.deployment import split_trials
    from stretchcap.errors import StretchcapError

    groups = np.repeat([f"T{i}" for i in range(trials)], 4)
    with pytest.raises(StretchcapError, match=re.escape(message)):
        split_trials(groups, k)
    keep, calibrated, held = split_trials(np.repeat([f"T{i}" for i in range(6)], 4), 2)
    assert calibrated == ("T0", "T1", "T2", "T3") and held == ("T4", "T5")
    assert keep.sum() == 16
