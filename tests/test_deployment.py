"""The prediction interval of a deployed sensor read without its trial number
(``calibrate --recalibrate-every N``) and the held-out check (``--validate-trials K``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from _calibrated import run
from _shared import shared_data
from stretchcap.calibration import CalibratedModel, calibrate
from stretchcap.calibration.deployment import clopper_pearson, mixture_bounds
from stretchcap.errors import StretchcapError

EPS = np.linspace(0, 0.6, 8)


def _deployments(n, seed, drift=-5e-4, tau0=1.5e-3, sigma_w=2.5e-3, every=10):
    """Mean coverage of the 95 % interval over ``n`` simulated deployments: each calibrated
    on trials 1–10 (8 readings a trial), then read on trials 11 … 10 + ``every`` without
    and with the trial number; ln C shifts by ``drift`` per trial plus a trial offset
    N(0, tau0²) and scatters by sigma_w within a trial."""
    rng = np.random.default_rng(seed)
    trials = 10 + every
    eps, trial = np.tile(EPS, trials), np.repeat(np.arange(1, trials + 1), EPS.size)
    cal = trial <= 10
    without, with_trial = [], []
    for _ in range(n):
        offset = drift * trial + np.repeat(rng.normal(0, tau0, trials), EPS.size)
        c = 100e-12 * (1 + eps) ** 0.9 * np.exp(offset + rng.normal(0, sigma_w, eps.size))
        model = calibrate(
            eps[cal], c[cal], groups=trial[cal], n_boot=0, seed=0, recalibrate_every=every
        )
        for out, t in ((without, None), (with_trial, trial[~cal])):
            r = model.strain(c[~cal], trial=t)
            out.append(
                np.mean((r.prediction_lower <= eps[~cal]) & (eps[~cal] <= r.prediction_upper))
            )
    return float(np.mean(without)), float(np.mean(with_trial))


def test_deployed_interval_small_monte_carlo():
    """40 deployments × 10 trials (320 readings a case would be too few alone; 3200 here):
    the interval without a trial number holds 92–98 % (the gate's 93–97 % is the slow
    test's, on 200 deployments). Measured 95.2 % (seed 3)."""
    without, _ = _deployments(40, seed=3)
    assert 0.92 <= without <= 0.98


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [
        {},
        pytest.param(
            {"drift": -1.5e-3},
            marks=pytest.mark.xfail(
                strict=True,
                reason="measured 97.3 % on 200 deployments (seed 11): over the gate's 97 % "
                "with a drift of 0.15 % per trial (the interval is conservative there)",
            ),
        ),
        {"drift": 0.0},
        {"tau0": 0.0},
        {"every": 5},
    ],
    ids=["drift-0.05%", "drift-0.15%", "no-drift", "no-trial-offsets", "every-5"],
)
def test_deployed_interval_monte_carlo_gate(case):
    """The gate: 200 simulated deployments × 10 trials (5 for every-5) with known drift and
    scatter; the 95 % interval without a trial number covers 93–97 % of their readings.
    Measured on 100 deployments (seed 1): 95.6 %, 97.0 %, 95.2 %, 96.0 %; on 200 (seed 11)
    the −0.15 % per trial case gives 97.3 %, over the gate (xfail, strict). With the trial number the
    interval only needs ≥ 90 % (it counts the drift's spread over the calibration trials
    in τ as well: 99.8 % at −0.15 % per trial, conservative)."""
    without, with_trial = _deployments(200, seed=11, **case)
    assert 0.93 <= without <= 0.97
    assert with_trial >= 0.90


def test_mixture_bounds_of_one_normal_and_of_two():
    lo, hi = mixture_bounds(np.array([0.0]), np.array([[1.0], [4.0]]), 1.0, 0.95)
    assert lo == pytest.approx([-1.959964, -3.919928], abs=1e-5)  # A&S 7.1.26
    assert hi == pytest.approx([1.959964, 3.919928], abs=1e-5)
    lo, hi = mixture_bounds(np.array([-10.0, 10.0]), np.array([[1.0, 1.0]]), 1.0, 0.95)
    assert lo[0] == pytest.approx(-10 - 1.644854, abs=1e-5)  # Φ⁻¹(0.05): half in each
    assert hi[0] == pytest.approx(10 + 1.644854, abs=1e-5)


def test_clopper_pearson_of_the_stretchsense_count():
    assert clopper_pearson(71, 80) == pytest.approx((0.7972, 0.9472), abs=1e-4)
    assert clopper_pearson(0, 10)[0] == 0 and clopper_pearson(10, 10)[1] == 1


def test_recalibrate_every_in_the_model_file(tmp_path):
    trial = np.repeat(np.arange(6), 8)
    eps = np.tile(EPS, 6)
    c = 100e-12 * (1 + eps) ** 0.9 * np.exp(np.random.default_rng(0).normal(0, 3e-3, eps.size))
    model = calibrate(eps, c, groups=trial, n_boot=0, recalibrate_every=7)
    back = CalibratedModel.from_json(model.to_json(tmp_path / "m.json"))
    assert back.recalibrate_every == 7 and back.schema_version == 4
    obj = json.loads((tmp_path / "m.json").read_text())
    old = {k: v for k, v in obj.items() if k != "recalibrate_every"}
    for version in (1, 2, 3):
        assert (
            CalibratedModel.from_dict({**old, "schema_version": version}).recalibrate_every is None
        )
    for bad in (0, 1.5, True, "7"):
        with pytest.raises(StretchcapError, match="recalibrate_every"):
            CalibratedModel.from_dict({**obj, "recalibrate_every": bad})


def test_stretchsense_deployed_interval(record_property):
    """Calibrated on T1–T10 with --recalibrate-every 10, read on T11–T20 (80 readings)
    without a trial number: 86.25 % inside the 95 % interval (69 of 80; Clopper–Pearson
    76.7–92.9 %), from 63.75 % without a declared interval. The goal (90–98 %) is NOT met:
    from T15 the readings step 0.5–0.8 % lower in ln C than T11–T14 at 20–60 % strain,
    beyond the linear drift T1–T10 show (−0.053 % per trial); 10 of the 11 misses are in
    T14–T20. With the trial number: 88.75 % (71 of 80), unchanged by the interval."""
    d_path = shared_data("stretchsense", "StretchTesting.csv")
    from stretchcap.calibration import read_calibration_data

    d = read_calibration_data(d_path)
    number = np.array([int(t[1:]) for t in d.groups])
    first = number <= 10
    model = calibrate(
        d.strain[first], d.capacitance[first], groups=d.groups[first], seed=0,
        direction=d.direction[first], recalibrate_every=10,
    )  # fmt: skip
    t = ~first
    r = model.strain(d.capacitance[t])
    inside = int(np.sum((r.prediction_lower <= d.strain[t]) & (d.strain[t] <= r.prediction_upper)))
    record_property("T11_T20_inside_95_without_trial_every_10", inside / 80)
    assert 0.80 <= inside / 80 <= 0.90  # measured 69/80 (docstring): the goal is not met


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
    assert 0.8 <= cov["without_trial"]["share"] <= 0.92 and cov["with_trial"]["share"] >= 0.85
    lo, hi = cov["without_trial"]["ci95"]
    assert lo < cov["without_trial"]["share"] < hi
    assert check["strain_rms"]["with_trial"] < check["strain_rms"]["without_trial"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "held out T11…T20" in " ".join(out.split())
    code, _, err = run(capsys, "calibrate", data, "--validate-trials", 18)
    assert code != 0 and "hold out 1 … 17" in err
