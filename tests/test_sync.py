"""Tests of stretchcap.sync: synthetic round trips with known offsets, and the real imada set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import StretchcapError
from stretchcap.io import parse_bluehill, parse_e4980, read_frame_times, read_frames
from stretchcap.io.imada import read_imada
from stretchcap.sync import align, estimate_offset, fracture_time, offset_from_event

L0 = 0.110  # m, the docs/manifest.md example
RATE = 0.005  # m/s, the paper's 5 mm/s


def _tensile(hz: float = 50.0) -> pd.DataFrame:
    """Hold 2 s, stretch to 150 % at 5 mm/s, hold 3 s, return, hold."""
    t = np.arange(0.0, 80.0, 1.0 / hz)
    top = 1.5 * L0
    t_up = 2.0 + top / RATE
    ext = np.clip((t - 2.0) * RATE, 0.0, top)
    ext = np.where(t > t_up + 3.0, np.clip(top - (t - t_up - 3.0) * RATE, 0.0, None), ext)
    return pd.DataFrame({"time_s": t, "extension_m": ext, "load_n": 20.0 * ext / L0})


def _lcr(tensile, offset, seed, drift=0.0, noise_f=0.05e-12, sag=0.05, hz=20.0):
    """A linear sensor (C0 50 pF, GF 0.9) whose Cp sags above 100 %, read on the host clock."""
    rng = np.random.default_rng(seed)
    host = np.arange(offset - 5.0, offset + 90.0, 1.0 / hz) + rng.normal(0, 0.002, 1)[0]
    eps = np.interp((host - offset) * (1 + drift), tensile.time_s, tensile.extension_m) / L0
    c = 50e-12 * (1 + 0.9 * eps) * (1 - sag * np.clip(eps - 1, 0, None) ** 2)
    c = c + rng.normal(0, noise_f, host.size)
    return pd.DataFrame({"time_s": host, "capacitance_f": c, "dissipation": 0.01 + 0.02 * eps})


def test_offset_round_trip_within_uncertainty():
    tensile = _tensile()
    est = estimate_offset(tensile, _lcr(tensile, 12.5, seed=1))
    assert est.method == "xcorr+lsq" and est.correlation > 0.5
    assert 0 < est.offset_std_s < 0.02  # 20 ms: a tenth of the LCR's 50 ms interval at most
    assert abs(est.offset_s - 12.5) < 3 * est.offset_std_s  # 3 σ: 99.7 % if σ is right


def test_offset_uncertainty_covers_truth():
    tensile = _tensile()
    z = []
    for seed in range(30):
        true = 5.0 + 20.0 * np.random.default_rng(100 + seed).random()
        est = estimate_offset(tensile, _lcr(tensile, true, seed=seed))
        z.append((est.offset_s - true) / est.offset_std_s)
    # nominal 95 % within 2 σ; ≥ 24/30 (80 %) has probability < 1e-3 of failing if σ is right
    assert np.mean(np.abs(z) < 2) >= 0.8


def test_drift_fitted():
    tensile = _tensile()
    # one stretch-and-return determines drift only to ~1e-4: use a poor clock, 2 ms per s
    est = estimate_offset(tensile, _lcr(tensile, 8.0, seed=3, drift=2e-3), fit_drift=True)
    assert abs(est.drift - 2e-3) < 3 * est.drift_std and est.drift_std < 5e-4
    assert abs(est.offset_s - 8.0) < 3 * est.offset_std_s


def test_sagging_cp_matched_through_series_correction():
    # a series R–C whose electrode resistance climbs with strain: Cp = Cs / (1 + D²) rises,
    # then falls above ≈ 100 % (Impedance Measurement Handbook, sec. 1); D is logged too
    tensile = _tensile()
    rng = np.random.default_rng(12)
    host = np.arange(0.0, 95.0, 0.05)
    eps = np.interp(host - 10.0, tensile.time_s, tensile.extension_m) / L0
    cs = 50e-12 * (1 + 0.9 * eps)
    d = 2 * np.pi * 400.0 * cs * 2e5 * (1 + 20 * (eps / 1.5) ** 4)
    cp = cs / (1 + d**2) + rng.normal(0, 0.05e-12, host.size)
    assert np.argmax(cp) < np.argmax(cs)  # the raw reading peaks early: it sags
    lcr = pd.DataFrame({"time_s": host, "capacitance_f": cp, "dissipation": d})
    est = estimate_offset(tensile, lcr)
    assert abs(est.offset_s - 10.0) < 3 * est.offset_std_s and est.offset_std_s < 0.02


def test_max_offset_restricts_search():
    tensile = _tensile()
    with pytest.raises(StretchcapError, match="do not overlap in time for any offset"):
        estimate_offset(tensile, _lcr(tensile, 300.0, seed=1), max_offset_s=10.0)


def test_max_offset_bounds_the_refinement_too():
    """Inside the bound the refined offset is the free one; a bound just short of the true
    offset (12.5 s) would put the refinement on its edge: refused, naming the window."""
    tensile = _tensile()
    lcr = _lcr(tensile, 12.5, seed=4)
    free = estimate_offset(tensile, lcr)
    bounded = estimate_offset(tensile, lcr, max_offset_s=13.0)
    assert bounded.offset_s == pytest.approx(free.offset_s, abs=1e-6)
    assert abs(bounded.offset_s - 12.5) < 3 * bounded.offset_std_s
    with pytest.raises(StretchcapError, match=r"bound \|τ\| = 12 s .*clock_offset_window_s"):
        estimate_offset(tensile, lcr, max_offset_s=12.0)


def test_align_strain_and_frames_with_given_offset():
    tensile = _tensile()
    lcr = _lcr(tensile, 12.5, seed=2)
    frames = pd.DataFrame({"frame": ["f0.png", "f1.png", "far.png"], "time_s": [14.5, 40.0, 500.0]})
    synced = align(tensile, lcr, frames, l0_m=L0, clock_offset_s=12.5)
    assert synced.offset_s == 12.5 and synced.offset_std_s == 0.0
    out = synced.lcr
    assert out["time_s"].between(0, 80).all()
    expected = np.interp(out["host_time_s"] - 12.5, tensile.time_s, tensile.extension_m) / L0
    assert_allclose(out["strain"], expected, atol=1e-12)  # Eq (T2), same interpolation
    f = synced.frames
    assert_allclose(f["time_s"].iloc[:2], [2.0, 27.5])
    assert_allclose(f["strain"].iloc[0], 0.0, atol=1e-12)  # 2.0 s: end of the hold
    assert_allclose(f["strain"].iloc[1], (27.5 - 2.0) * RATE / L0)
    cap = np.interp(40.0, lcr.time_s, lcr.capacitance_f)
    assert_allclose(f["capacitance_f"].iloc[1], cap)
    assert np.isnan(f["strain"].iloc[2]) and np.isnan(f["capacitance_f"].iloc[2])


def test_align_estimates_when_no_offset():
    tensile = _tensile()
    synced = align(tensile, _lcr(tensile, 12.5, seed=4), l0_m=L0)
    assert abs(synced.offset_s - 12.5) < 3 * synced.offset_std_s


def test_readers_into_sync():
    tensile = _tensile(hz=50)
    lcr = _lcr(tensile, 3.0, seed=5)
    csv = "Time,Extension,Load\n(s),(mm),(N)\n" + "\n".join(
        f"{t:.3f},{e * 1e3:.5f},{f:.4f}" for t, e, f in tensile.itertuples(index=False)
    )
    host = "time_s,cp_f,d\n" + "\n".join(
        f"{t:.4f},{c:.6e},{d:.5f}" for t, c, d in lcr.itertuples(index=False)
    )
    t_df, _ = parse_bluehill(csv)
    l_df, _ = parse_e4980(host)
    est = estimate_offset(t_df, l_df)
    assert abs(est.offset_s - 3.0) < 3 * est.offset_std_s


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"clock_offset_s": 1000.0}, "do not overlap in time: the LCR log"),
        ({"clock_offset_s": 0.0, "l0_m": -1.0}, "l0_m -1.0: must be > 0"),
    ],
)
def test_align_errors(kwargs, match):
    tensile = _tensile()
    lcr = _lcr(tensile, 12.5, seed=1)
    kwargs = {"l0_m": L0, **kwargs}
    with pytest.raises(StretchcapError, match=match):
        align(tensile, lcr, **kwargs)


def test_align_needs_an_offset_source_and_columns():
    tensile = _tensile()
    frames = pd.DataFrame({"frame": ["a"], "time_s": [1.0]})
    with pytest.raises(StretchcapError, match="no clock offset given and no LCR log"):
        align(tensile, None, frames, l0_m=L0)
    with pytest.raises(StretchcapError, match="no 'extension_m' column"):
        align(tensile.drop(columns="extension_m"), None, frames, l0_m=L0, clock_offset_s=0.0)
    with pytest.raises(StretchcapError, match="does not change in time"):
        estimate_offset(tensile.assign(extension_m=0.0), _lcr(tensile, 1.0, seed=1))


def test_offset_from_event():
    est = offset_from_event(10.0, 11.0, 11.2, tensile_time_std_s=0.01)
    assert_allclose(est.offset_s, 1.1)
    assert_allclose(est.offset_std_s, np.hypot(0.2 / np.sqrt(12), 0.01))
    with pytest.raises(StretchcapError, match="must be later"):
        offset_from_event(10.0, 11.2, 11.0)


def _imada(name: str) -> Path:
    return shared_data("imada_ut", name)


def test_imada_frames_and_force_on_one_clock():
    force, _ = read_imada(_imada("data_tensile/1mm_100 overlap infill.csv"))
    times, _ = read_frame_times(_imada("img_png/_image_times.txt"))
    frames = read_frames(_imada("img_png"), times)
    t_break = fracture_time(force)
    assert_allclose(t_break, 14.77, atol=0.02)  # SOURCE.md: load falls to 0 around 14.77 s
    table = frames.table()
    # the break lies between frames 143 and 144 (SOURCE.md: 144 is the first showing it)
    est = offset_from_event(t_break, table.time_s.iloc[142], table.time_s.iloc[143])
    assert_allclose(est.offset_s, 1.5, atol=0.2)  # SOURCE.md: 1.44–1.55 s, ±0.2 s tolerance
    synced = align(force, None, table, l0_m=0.05, offset=est)
    f = synced.frames
    # intact through frame 143: at least the ≈ 4 N preload, and the 152 N peak is seen
    assert (f["load_n"].iloc[2:143] >= 3).all() and f["load_n"].iloc[:143].max() > 140
    assert f["load_n"].iloc[143] < 10 and f["time_s"].iloc[143] >= t_break
    # independent check on the images: the gap of frame 144 darkens the gauge band
    band = (slice(112, 195), slice(265, 310))  # SOURCE.md: rows ≈ 112–195, gap x ≈ 265–310
    before, after = frames[142].image[band].mean(), frames[143].image[band].mean()
    assert after < 0.5 * before


# --- end to end: the virtual lab's files, read and synchronized ---------------------------------


@pytest.fixture(scope="module")
def virtual_campaign(tmp_path_factory):
    from stretchcap.virtual_lab import simulate_campaign

    root = tmp_path_factory.mktemp("lab") / "lab"
    simulate_campaign(root, designs=["standard"], samples=4, seed=11)
    return root


def test_simulate_read_sync_recovers_offset_and_capacitance(virtual_campaign):
    """simulate → read → sync: the true clock offset within its uncertainty (4σ, or 20 ms,
    the LCR's reading interval is 50 ms) and the true capacitance within the noise."""
    import json

    from stretchcap.io import read_bluehill, read_e4980, read_manifest
    from stretchcap.measurement import series_capacitance

    campaign, _ = read_manifest(virtual_campaign)
    truth = json.loads((virtual_campaign / "truth" / "campaign.json").read_text())
    for sample in campaign.samples:
        true = truth["samples"][sample.id]
        tensile, _ = read_bluehill(sample.tensile)
        lcr, _ = read_e4980(sample.lcr)
        synced = align(tensile, lcr, l0_m=sample.l0)
        err = synced.offset_s - true["clock_offset_s"]
        assert abs(err) <= max(4 * synced.offset_std_s, 0.020), (sample.id, err)
        # capacitance: the series-corrected total minus the tabs against the truth file's
        # active capacitance at the same LCR readings, below the sag (strain < 100 %)
        rows = pd.read_csv(virtual_campaign / "truth" / f"{sample.id}.csv")
        rows = rows[rows["kind"] == "lcr"].reset_index(drop=True)
        rec = synced.lcr.merge(rows, left_on="host_time_s", right_on="time_s", suffixes=("", "_t"))
        use = rec["nominal_strain"].between(0.0, 1.0)
        cs = series_capacitance(rec["capacitance_f"], rec["dissipation"])[use] * 1e12
        active = cs - true["tab_capacitance_pf"]
        resid = active - rec["capacitance_pf"][use]
        # the virtual meter's noise: 0.02 pF ⊕ 0.05 % of ~50-120 pF ≈ 0.07 pF rms
        assert abs(resid.mean()) < 0.05
        assert resid.std() < 0.12
