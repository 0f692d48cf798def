"""The virtual lab's cyclic profile: the metrics of its lab files recover its true hysteresis
and C0 drift (issue 14: hysteresis within 0.5 % FS, drift within 0.1 pF), and the clock
offset anchored at the first dwell recovers the drawn one to its stated uncertainty."""

import json

import numpy as np
import pytest

from stretchcap.cycles import analyze_cycles, anchored_offset, segment
from stretchcap.errors import StretchcapError
from stretchcap.io import read_bluehill, read_e4980
from stretchcap.measurement import series_capacitance
from stretchcap.virtual_lab import CyclicProfile, simulate_campaign


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("cyclic") / "lab"
    profile = CyclicProfile(cycles=3, speed_factors=(1.0, 2.0))
    simulate_campaign(
        out, ["standard"], samples=1, seed=5, frame_scale=0.3, profile=profile, workers=1
    )
    return out


def measured(folder, truth):
    tensile, _ = read_bluehill(folder / "tensile.csv")
    lcr, _ = read_e4980(folder / "lcr.csv")
    cs = series_capacitance(lcr["capacitance_f"].to_numpy(), lcr["dissipation"].to_numpy())
    t_host = lcr["time_s"].to_numpy()
    t, x = tensile["time_s"].to_numpy(), tensile["extension_m"].to_numpy()
    offset = anchored_offset(t, x, t_host, cs)
    strain = np.interp(t_host - offset.offset_s, t, x) / (round(truth["l0_mm"], 1) * 1e-3)
    return offset, strain, cs, t_host


def test_metrics_recover_the_truth(campaign):
    truth = json.loads((campaign / "truth" / "campaign.json").read_text())
    sample = truth["samples"]["standard-1"]
    offset, strain, cs, t_host = measured(campaign / "standard-1", sample)
    # noise-limited (0.02 pF ⊕ 0.05 % at 20 Hz): −2 … 11 ms over seeds 1, 2, 3, 5, σ ≈ 4 ms;
    # sync.estimate_offset on the same files is ≈ 130 ms off (hysteresis biases it)
    err = abs(offset.offset_s - sample["clock_offset_s"])
    assert err < 3 * offset.offset_std_s and err < 0.015
    report = analyze_cycles(strain, cs, segment(strain).cycles, time=t_host)
    true = sample["cycles"]
    assert len(report.cycles) == len(true["hysteresis_fs"]) == 6  # 3 cycles at 2 speeds
    h = np.array([m.hysteresis_fs for m in report.cycles])
    assert np.all(np.array(true["hysteresis_fs"]) > 0.005)  # a hysteresis worth measuring
    assert np.max(np.abs(h - true["hysteresis_fs"])) < 0.005  # issue 14: within 0.5 % FS
    drift = report.c0_drift["total"] * 1e12
    assert abs(drift - true["c0_drift_pf"]["total"]) < 0.1  # issue 14: within 0.1 pF
    assert len(report.rates) == 2  # two speeds: rate dependence reported
    assert report.rates[1]["hysteresis_fs"] > report.rates[0]["hysteresis_fs"]  # faster lags more
    assert truth["profile"]["kind"] == "cyclic" and truth["profile"]["tau_s"] > 0


def test_profile_refuses_bad_values():
    with pytest.raises(StretchcapError, match="cycles = 0"):
        CyclicProfile(cycles=0)
    with pytest.raises(StretchcapError, match="dwell_s"):
        CyclicProfile(dwell_s=-1.0)
    with pytest.raises(StretchcapError, match="speed_factors"):
        CyclicProfile(speed_factors=())


def test_the_lag_is_lsims_first_order_hold():
    """The two-tap recursion of ``_lagged`` against scipy's own ``lsim`` (the independent
    integrator it replaces) on a uniform grid: equal to rounding."""
    import scipy.signal

    from stretchcap.virtual_lab.cyclic import CyclicProfile, _lagged

    profile = CyclicProfile(cycles=1)
    t = np.arange(0.0, 40.0, 5e-3)
    h = -0.4 * np.log1p(np.interp(t, [0, 10, 12, 25, 40], [0, 1.5, 1.5, 0, 0]))
    _, q, _ = scipy.signal.lsim(([1.0], [profile.tau_s, 1.0]), h, t)
    want = (1 - profile.delayed_share) * h + profile.delayed_share * q
    np.testing.assert_allclose(_lagged(t, h, profile), want, rtol=0, atol=1e-12)


def test_a_record_longer_than_the_limit_is_refused_before_anything_is_written(tmp_path):
    from stretchcap.virtual_lab.cyclic import CyclicPull

    ok = CyclicPull(0.11, 0.005, CyclicProfile(cycles=3, dwell_s=2.0, speed_factors=(1.0, 2.0)))
    assert ok.duration == pytest.approx(323.0)  # the knots' duration, what the check adds up
    with pytest.raises(
        StretchcapError, match=r"cycles = 1000 and dwell_s = 3600 s.* h; at most 4 h"
    ):
        simulate_campaign(
            tmp_path / "D",
            designs=["standard"],
            samples=1,
            frame_scale=0.05,
            profile=CyclicProfile(cycles=1000, dwell_s=3600.0),
        )
    assert not (tmp_path / "D").exists()
