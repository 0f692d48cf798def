"""One sample's analysis: the gauge's uncertainty carried into its per-frame ν (issue 12 item 3)."""

import json

import numpy as np
import pandas as pd
import pytest

from stretchcap import pipeline
from stretchcap.virtual_lab import render, simulate_campaign


def _analyzed(root, noise, monkeypatch, out=None):
    """A virtual standard design (one width and one thickness sample, frames at half scale)
    whose frames carry pixel noise σ = ``noise`` grey levels (the lab's default is 2)."""
    monkeypatch.setitem(render.GREY, "noise", noise)
    simulate_campaign(root, designs=["standard"], samples=2, seed=3, workers=1, frame_scale=0.5)
    return pipeline.analyze(root, out, workers=1)


@pytest.fixture(scope="module")
def quiet_and_noisy(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        quiet = _analyzed(tmp_path_factory.mktemp("quiet") / "lab", 2.0, mp,
                          tmp_path_factory.mktemp("out") / "results")  # fmt: skip
        noisy = _analyzed(tmp_path_factory.mktemp("noisy") / "lab", 8.0, mp)
    return quiet, noisy


def _random_part(frames: pd.DataFrame) -> np.ndarray:
    """u(ν)'s random part: the total less the systematic part, in quadrature."""
    u, s = frames["nu_hencky_u"].to_numpy(float), frames["nu_hencky_u_sys"].to_numpy(float)
    return np.sqrt(np.clip(u**2 - s**2, 0.0, None))


def test_noisier_frames_give_a_larger_uncertainty_of_nu(quiet_and_noisy):
    """Four times the pixel noise: the width frames' median random u(ν_w) grows (measured
    0.00075 → 0.0030), while ν itself stays where it was (the noise is not a bias)."""
    quiet, noisy = quiet_and_noisy
    u = {}
    for name, result in (("quiet", quiet), ("noisy", noisy)):
        width = result.poisson[result.poisson["direction"] == "w"]
        ok = np.isfinite(width["nu_hencky"])
        assert np.all(np.isfinite(width.loc[ok, "nu_hencky_u"]))
        assert np.all(width.loc[ok, "nu_hencky_u"] > 0)
        assert np.all(width.loc[ok, "nu_hencky_u"] >= width.loc[ok, "nu_hencky_u_sys"])
        assert np.all(np.isnan(width.loc[~ok, "nu_hencky_u"]))  # no ν, no u(ν)
        u[name] = float(np.median(_random_part(width[ok])))
        u[name + " nu"] = float(np.median(width.loc[ok, "nu_hencky"]))
    assert u["noisy"] > 1.5 * u["quiet"]
    assert u["noisy nu"] == pytest.approx(u["quiet nu"], abs=0.01)


_TRUTH = {"w": "imaged_mm", "t": "thickness_mm"}
"""What the gauge measures, in the truth: the imaged width; the thickness of the material the
tracker follows (the truth's ``imaged_mm`` of a side view is the mean over the frame's rows,
other material at every strain)."""


@pytest.mark.parametrize(
    ("noise", "direction"),
    [
        (0, "w"),
        pytest.param(0, "t", marks=pytest.mark.xfail(strict=True, reason=(
            "u(ν_t) too wide at the lab's noise: measured 0.45; the 60 rows' widths vary "
            "smoothly (the material's waves and texture), their differences correlate and the "
            "AR(1) ρ of GaugeResult.u_mm is clipped at 0.95 on the reference frame"))),
        (1, "w"),
        (1, "t"),
    ],
)  # fmt: skip
def test_u_of_nu_matches_the_error_against_truth(quiet_and_noisy, noise, direction):
    """Issue 26 item 2 in ν: on the virtual lab's frames the error of each frame's Hencky ν
    against the truth's (:data:`_TRUTH`, ``truth/``) over u(ν) has an RMS of 0.5–2, at both
    noise levels (measured at the lab's noise and at 4 ×: ν_w 0.77, 0.59 (1.25, 0.77 with the
    random part alone; issue 12's u gave 0.09); ν_t 0.45 (xfail), 1.06, with a bias of +0.013
    that u does not model)."""
    result = quiet_and_noisy[noise]
    rows = result.poisson[(result.poisson["direction"] == direction)]
    sample = str(rows["sample"].iloc[0])
    truth = pd.read_csv(result.results["experiment"] + f"/truth/{sample}.csv")
    column = _TRUTH[direction]
    x = rows.merge(truth[truth["kind"] == "frame"][["frame", column]], on="frame")
    ref = float(np.median(x.loc[np.abs(x["strain"]) < 0.01, column]))
    ok = np.isfinite(x["nu_hencky"])
    true_nu = -np.log(x.loc[ok, column] / ref) / np.log1p(x.loc[ok, "strain"])
    z = (x.loc[ok, "nu_hencky"] - true_nu) / x.loc[ok, "nu_hencky_u"]
    rms = float(np.sqrt(np.mean(z**2)))
    print(f"RMS(error / u) of ν_{direction}, noise × {4 if noise else 1}: {rms:.2f}")  # -s
    assert 0.5 <= rms <= 2.0, (direction, sample, rms)


def test_the_uncertainty_reaches_the_output_files(quiet_and_noisy):
    quiet, _ = quiet_and_noisy
    poisson = pd.read_csv(quiet.out / "poisson.csv")
    added = ["nu_hencky_u", "nu_cauchy_u", "nu_hencky_u_sys", "nu_cauchy_u_sys"]
    assert list(poisson.columns[-4:]) == added  # appended after the older columns
    mean = pd.read_csv(quiet.out / "poisson_mean.csv")
    assert {"gauge_u", "gauge_u_sys"} <= set(mean.columns)
    banded = mean[(mean["direction"] == "w") & (mean["n"] == 1)]
    assert np.all(banded["gauge_u"] > 0)  # one sample: the mean's u is that sample's u
    assert np.all(banded["gauge_u"] >= banded["gauge_u_sys"])
    res = json.loads((quiet.out / "results.json").read_text())
    one = quiet.poisson[quiet.poisson["sample"] == "standard-1"]
    entry = res["samples"]["standard-1"]
    assert entry["nu_hencky_u_median"] == pytest.approx(np.nanmedian(one["nu_hencky_u"]))
    assert entry["nu_hencky_u_sys_median"] == pytest.approx(np.nanmedian(one["nu_hencky_u_sys"]))
    nu_w = res["designs"]["standard"]["poisson"]["nu_w"]
    assert nu_w["gauge_u_median"] >= nu_w["gauge_u_sys_median"] > 0


@pytest.mark.parametrize("sample_id", ["standard-1", "standard-2"])  # width, thickness
def test_measure_and_analyze_share_the_gauge(quiet_and_noisy, sample_id):
    """Issue 26 item 2: ``measure``'s gauge (:func:`stretchcap.imaging.gauge_frames`, on the
    frames, scale, window and edge-level frames that ``analyze`` used) gives ``analyze``'s
    dimension of every frame to the bit; both systematic parts are taken from the same
    readings (:func:`stretchcap.imaging.systematic_readings`): ``*_u_sys_mm`` half their
    range, u_sys(ν) half the range of the ν they give against their own rest medians; u(ν)
    (``poisson.csv``'s ``nu_hencky_u``) is the random part from ``*_u_mm`` and u_sys(ν) in
    quadrature; and on the frames measured at the levels those readings are the frame's
    value and its :func:`~stretchcap.imaging.level_readings`, measured here on the frame
    alone (width)."""
    from stretchcap import imaging, io, paper
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.sample import _MIN_REST_STRAIN_FRAMES, _level_frames

    root = quiet_and_noisy[0].results["experiment"]
    campaign, _ = io.read_manifest(root)
    sample = next(s for s in campaign.samples if s.id == sample_id)
    settings = AnalysisSettings()
    traces = []
    r = pipeline.process_sample(sample, campaign.designs[sample.design], settings,
                                draw=lambda trace, _: traces.append(trace) or {})  # fmt: skip
    (trace,) = traces
    assert r.error is None and r.frames is not None
    paths = [p for p, _ in trace.frames]
    strain = np.array([e for _, e in trace.frames])
    chosen = _level_frames(strain, settings)
    assert 3 <= len(chosen) <= paper.GAUGE_SYS_FRAMES
    gauged = imaging.gauge_frames(paths, kind=trace.view, px_per_mm=trace.px_per_mm,
                                  roi_mm=trace.roi_mm, workers=1,
                                  stretches=(1.0 + strain).tolist()
                                  if trace.view == "thickness" else None,
                                  roi_centre_mm=trace.roi_centre_mm, at_levels=chosen)  # fmt: skip
    value = gauged.table[f"{trace.view}_mm"].to_numpy(float)
    np.testing.assert_array_equal(value * 1e-3, r.frames["dimension_m"].to_numpy(float))
    nu = r.frames["nu_hencky"].to_numpy(float)
    usable = np.isfinite(nu)
    ok = np.array([not imaging.serious(f) for f in r.frames["flags"].astype(str)])
    at_rest = ok & np.isfinite(value) & (np.abs(strain) < max(settings.rest_strain,
                                                              _MIN_REST_STRAIN_FRAMES))  # fmt: skip
    readings = imaging.systematic_readings(value, gauged.levels)
    assert readings.shape[1] >= 3  # the value and at least two readings of the levels
    u_sys = gauged.table[f"{trace.view}_u_sys_mm"].to_numpy(float)
    np.testing.assert_allclose(u_sys, 0.5 * np.ptp(readings, axis=1), rtol=1e-12)
    lateral = readings[usable] / np.median(readings[at_rest], axis=0)
    spread = -np.log(lateral) / np.log1p(strain[usable])[:, None]
    np.testing.assert_allclose(r.frames["nu_hencky_u_sys"].to_numpy(float)[usable],
                               0.5 * np.ptp(spread, axis=1), rtol=1e-9, atol=1e-15)  # fmt: skip
    # u(ν) is the random part (GUM first order, from measure's *_u_mm: the frame's and the
    # rest median's, √(π/2) × rms u / √m) and the systematic part in quadrature
    u = gauged.table[f"{trace.view}_u_mm"].to_numpy(float)
    ref = np.median(value[at_rest])
    u_ref = np.sqrt(np.pi / 2 * np.mean(u[at_rest] ** 2) / at_rest.sum())
    random = np.hypot(u[usable] / value[usable], u_ref / ref) / np.log1p(strain[usable])
    np.testing.assert_allclose(r.frames["nu_hencky_u"].to_numpy(float)[usable],
                               np.hypot(random, 0.5 * np.ptp(spread, axis=1)), rtol=1e-9)  # fmt: skip
    if trace.view == "width":
        from stretchcap.imaging.sequence import width_in_window
        from stretchcap.io.frames import read_gray

        for i in chosen:
            alone = width_in_window(read_gray(paths[i]), trace.px_per_mm, trace.roi_mm,
                                    centre_mm=trace.roi_centre_mm,
                                    edge_levels=paper.GAUGE_EDGE_LEVELS)  # fmt: skip
            own = np.r_[
                alone.value_mm,
                imaging.level_readings(alone.level_values_mm, paper.GAUGE_EDGE_LEVELS),
            ]
            np.testing.assert_allclose(readings[i], own, rtol=1e-12)


def _synthetic_ratios(monkeypatch, level_flags: str):
    """:func:`~stretchcap.pipeline.sample._frame_ratios` of a width sample of 21 frames (3 at
    rest, then to 100 %, ν 0.4 exactly, u 0.01 mm), the gauge replaced by these numbers: its
    frames measured at the edge levels flagged ``level_flags``, their 30 and 40 % levels
    2 and 1 % × the strain wider than the 50 % one."""
    from pathlib import Path

    from stretchcap.io.manifest import Sample
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline import sample as module
    from stretchcap.pipeline.results import SampleResult

    strain = np.r_[0.0, 0.0, 0.0, np.linspace(0.05, 1.0, 18)]
    value = 10.0 * (1.0 + strain) ** -0.4
    u = np.full(strain.size, 0.01)

    def gauge(sample, px_per_mm, frames, strain_, settings, at_levels):
        flags = np.array([level_flags if i in at_levels else "" for i in range(strain.size)])
        levels = {i: tuple(value[i] * (1.0 + d * strain[i]) for d in (0.02, 0.01, 0, 0, 0))
                  for i in at_levels}  # fmt: skip
        return value, u, flags, levels

    monkeypatch.setattr(module, "_gauge", gauge)
    sample = Sample("w1", "d", "width", 0.1, Path("t.csv"), Path("l.csv"), Path("frames"),
                    None, 10.0, 0.0)  # fmt: skip
    frames = pd.DataFrame({"frame": [f"f{i}.png" for i in range(strain.size)], "strain": strain})
    result = SampleResult("w1", "d", "width")
    table = module._frame_ratios(sample, frames, AnalysisSettings(), result)
    return table, result


def test_an_unknown_systematic_part_is_said_not_counted_as_zero(monkeypatch):
    """Issue 26 item 2's leftover: when every frame measured at the edge levels is flagged,
    u_sys(ν) is unknown (NaN); the sample gets a note saying so and what u(ν) is then (the
    random part alone); with the level frames usable it has a systematic part and no note."""
    flagged, result = _synthetic_ratios(monkeypatch, "no-strip")
    loaded = np.isfinite(flagged["nu_hencky"])
    assert loaded.sum() > 10
    assert np.all(np.isnan(flagged.loc[loaded, "nu_hencky_u_sys"]))
    (note,) = [n for n in result.notes if "systematic part" in n]
    assert note == (
        f"the gauge's systematic part is unknown on {int(loaded.sum())} of "
        f"{int(loaded.sum())} frames giving ν (all 5 frames measured at the edge levels were "
        "flagged): their u(ν) is the random part alone, nu_hencky_u_sys NaN"
    )
    fine, result = _synthetic_ratios(monkeypatch, "")
    assert not [n for n in result.notes if "systematic part" in n]
    ok = np.isfinite(fine["nu_hencky"])
    assert np.all(fine.loc[ok, "nu_hencky_u_sys"] > 0)
    # u(ν) is the random part alone there: the reference the one rest frame left (the two
    # measured at the levels are flagged), u(w₀) = √(π/2) u
    from stretchcap.poisson import ratio_uncertainty

    x = flagged[loaded]
    w = x["dimension_m"].to_numpy(float) * 1e3
    ref = float(flagged["dimension_m"].iloc[1]) * 1e3
    random = ratio_uncertainty(x["strain"].to_numpy(float), w, np.full(w.size, 0.01), ref,
                               float(np.sqrt(np.pi / 2) * 0.01), "hencky")  # fmt: skip
    np.testing.assert_allclose(x["nu_hencky_u"].to_numpy(float), random, rtol=1e-12)
