"""Acquisition with the virtual rig: analyze recovers the truth; interruptions keep the record.

The truth is the virtual lab's (stretchcap.virtual_lab.physics: the same sample drawn again
from its seed); the tolerances are the demo's (tests/test_demo.py, issue 5's acceptance):
empirical C at 150 % within 2 % of the true active capacitance, isotropic off by > 10 %.
"""

import errno
import tomllib

import numpy as np
import pytest

from stretchcap import io, pipeline
from stretchcap.acquire import acquire
from stretchcap.errors import StretchcapError
from stretchcap.pipeline import AnalysisSettings
from stretchcap.pipeline.design import predict_within_domain
from stretchcap.virtual_lab.physics import active_capacitance, gauge_strain
from stretchcap.virtual_lab.rig import VirtualRig

SPEED = 40.0  # the rig's clock against real time: a 39 s test in about 1 s
# the analysed samples run slower, so that a loaded machine (the rig runs in real time)
# still leaves the capture loop well ahead of the clock: 39 s of test in about 4 s
ANALYSED_SPEED = 10.0


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("acq") / "campaign"
    results = [
        acquire(
            out,
            f"standard-{i}",
            "standard",
            rig="virtual",
            speed_up=ANALYSED_SPEED,
        )  # fmt: skip
        for i in (1, 2)
    ]
    return out, results


def test_two_virtual_samples_analyze_to_the_truth_within_the_demo_tolerances(campaign):
    out, results = campaign
    assert all(r.status == "complete" and r.dropped == 0 for r in results)
    assert all(r.frames >= 25 for r in results)  # a frame every 5 % to 150 %: 31 planned
    s = pipeline.analyze(out).summaries["standard"]
    assert s.max_strain == pytest.approx(1.5, abs=0.01)
    true_c = []
    for i in (1, 2):
        sample = VirtualRig("standard", i).sample  # the same draws: same design, number, seed
        g = sample.geometry
        eg = gauge_strain(s.max_strain * g.stretchable_length, g)
        true_c.append(float(active_capacitance(g, *sample.ratios(), eg)))
    truth = np.mean(true_c)
    at = np.array([s.max_strain])
    emp = float(predict_within_domain(at, s.c0, s.model_params["empirical"])[0])
    iso = float(predict_within_domain(at, s.c0, s.model_params["isotropic"])[0])
    assert abs(emp / truth - 1) <= 0.02
    assert iso / truth - 1 < -0.10


def test_the_lab_files_are_in_the_readers_formats(campaign):
    out, _ = campaign
    lcr, meta = io.read_e4980(out / "standard-1" / "lcr.csv")
    assert meta["function"] == "CPD" and meta["n_flagged"] == 0
    assert np.all(np.diff(lcr["time_s"]) > 0)
    tensile, _ = io.read_bluehill(out / "standard-1" / "tensile.csv")
    assert tensile["extension_m"].max() == pytest.approx(1.5 * 0.1123, rel=0.01)
    times, _ = io.read_frame_times(out / "standard-1" / "frame_times.csv")
    assert len(times) == len(list((out / "standard-1" / "frames").glob("*.png")))


def test_appending_refuses_a_sample_already_there(campaign):
    out, _ = campaign
    with pytest.raises(StretchcapError, match="'standard-1' is already in the manifest"):
        acquire(out, "standard-1", "standard", rig="virtual", speed_up=SPEED)


def test_interrupted_acquisition_leaves_a_readable_incomplete_sample(tmp_path):
    def stop_midway(event):
        if event.strain > 0.5:
            raise KeyboardInterrupt

    r = acquire(tmp_path, "standard-1", "standard", rig="virtual", speed_up=SPEED,
                events=stop_midway)  # fmt: skip
    assert r.status == "incomplete" and r.readings > 0
    text = (tmp_path / "experiment.toml").read_text()
    entry = tomllib.loads(text)["samples"][0]
    assert entry["status"] == "incomplete"
    lcr, _ = io.read_e4980(tmp_path / "standard-1" / "lcr.csv")
    assert len(lcr) == r.readings
    tensile, _ = io.read_bluehill(tmp_path / "standard-1" / "tensile.csv")
    assert 0.5 <= tensile["extension_m"].max() / (entry["l0_mm"] * 1e-3) < 0.7
    times, _ = io.read_frame_times(tmp_path / "standard-1" / "frame_times.csv")
    assert len(times) == r.frames > 0
    # the analysis reads the incomplete sample and says so in its notes
    campaign, _ = io.read_manifest(tmp_path)
    sample = campaign.samples[0]
    assert sample.status == "incomplete"
    result = pipeline.process_sample(sample, campaign.designs["standard"], AnalysisSettings())
    assert "acquisition incomplete: analysed from what was recorded" in result.notes


def test_a_completed_sample_is_marked_complete(tmp_path):
    acquire(tmp_path, "half-length-1", "half-length", rig="virtual", speed_up=200,
            duration_s=3.0)  # fmt: skip
    entry = tomllib.loads((tmp_path / "experiment.toml").read_text())["samples"][0]
    assert entry["status"] == "complete"


def test_a_full_disk_names_the_file_and_keeps_what_was_recorded(tmp_path):
    written = []

    def full_disk(path, image):
        if len(written) == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        written.append(path)
        path.write_bytes(b"")

    with pytest.raises(StretchcapError, match=r"frame_0003\.png: No space left on device"):
        acquire(tmp_path, "standard-1", "standard", rig="virtual", speed_up=SPEED,
                frame_writer=full_disk)  # fmt: skip
    entry = tomllib.loads((tmp_path / "experiment.toml").read_text())["samples"][0]
    assert entry["status"] == "incomplete"
    times, _ = io.read_frame_times(tmp_path / "standard-1" / "frame_times.csv")
    assert list(times["frame"]) == [p.name for p in written]
    lcr, _ = io.read_e4980(tmp_path / "standard-1" / "lcr.csv")
    assert len(lcr) > 0


def test_without_a_tensile_signal_the_start_marker_is_the_offset_prior(tmp_path):
    rig = VirtualRig("standard", 1, speed_up=10)
    calls = iter(range(10**6))
    acquire(tmp_path, "standard-1", "standard", "width", lcr=rig.lcr, camera=rig.camera,
            clock=rig.clock, duration_s=5.0, l0_mm=rig.l0_mm, frame_interval_s=1.0,
            start_marker=lambda: next(calls) == 1)  # fmt: skip
    # the marker on the second poll: a loaded machine polls few times in 5 virtual s
    entry = tomllib.loads((tmp_path / "experiment.toml").read_text())["samples"][0]
    assert 0 < entry["clock_offset_guess_s"] < 5.0 and entry["clock_offset_window_s"] > 0
    assert "clock_offset_s" not in entry
    assert not (tmp_path / "standard-1" / "tensile.csv").exists()  # the Bluehill export, later
    times, _ = io.read_frame_times(tmp_path / "standard-1" / "frame_times.csv")
    assert len(times) in (5, 6)  # 0, 1, …, 5 s


def test_bad_settings_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(StretchcapError, match="no LCR meter"):
        acquire(tmp_path / "c", "s-1", "standard", duration_s=1.0, l0_mm=100.0)
    with pytest.raises(StretchcapError, match="unknown design 'nope'"):
        acquire(tmp_path / "c", "s-1", "nope", rig="virtual")
    assert not (tmp_path / "c").exists()


def test_a_scale_the_manifest_would_refuse_is_refused_before_anything_is_written(tmp_path):
    """Trust round two: px_per_mm 1e-300 was written as 0.0, which the manifest reader then
    refused for the whole campaign; the entry is checked by that reader first."""
    with pytest.raises(StretchcapError, match="px_per_mm"):
        acquire(tmp_path / "c", "s-1", "standard", rig="virtual", px_per_mm=1e-300)
    assert not (tmp_path / "c").exists()


def test_the_start_marker_bounds_the_clock_sync(tmp_path):
    """A sample with acquire's start marker (clock_offset_guess_s ± window) and no offset:
    the pipeline's coarse search starts inside the window and finds the true offset."""
    import dataclasses
    import json

    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["half-thickness"], samples=1, seed=2,
                            workers=1)  # fmt: skip
    truth = json.loads((lab / "truth" / "campaign.json").read_text())["samples"]
    true_offset = truth["half-thickness-1"]["clock_offset_s"]
    campaign, _ = io.read_manifest(lab)
    marked = dataclasses.replace(
        campaign.samples[0], clock_offset_guess_s=true_offset + 0.4, clock_offset_window_s=1.0
    )
    design = campaign.designs["half-thickness"]
    free = pipeline.process_sample(campaign.samples[0], design, AnalysisSettings())
    result = pipeline.process_sample(marked, design, AnalysisSettings())
    assert result.error is None
    # inside the window the bounded search finds what the free one does (the truth, within
    # the estimate's own 3 σ)
    assert result.offset_s == pytest.approx(free.offset_s, abs=1e-3)
    assert abs(result.offset_s - true_offset) < 3 * result.offset_std_s
    # a marker whose window misses the true offset: the refinement stops on the window's edge
    # and the sample is excluded with the reason (not synchronised to a wrong offset)
    wrong = dataclasses.replace(marked, clock_offset_guess_s=true_offset + 2.0)
    missed = pipeline.process_sample(wrong, design, AnalysisSettings())
    assert missed.error is not None and "clock_offset_window_s" in missed.error


def test_live_readings_are_si_and_the_lines_of_stretchcap_live_are_in_pf(tmp_path):
    """SI inside: a live reading carries the meter's Cp in F; the line ``stretchcap live``
    writes (LiveLine, the contract's ``capacitance_pf``) is the same reading in pF, its other
    fields unchanged and in the same order. A reading the meter flagged has no capacitance."""
    from dataclasses import astuple, fields

    from _calibrated import empirical
    from stretchcap.acquire import LiveLine, LiveReading, live, live_lines

    model = empirical(tmp_path)
    rig = VirtualRig("standard", 1, speed_up=100)
    readings = list(live(model, rig.lcr, rig.clock, count=3, band=False))
    # the standard sensor's Cp is tens of pF: a value in F, not in pF
    assert all(1e-11 < r.capacitance_f < 1e-9 for r in readings)
    names = [f.name for f in fields(LiveReading)]
    assert [f.name for f in fields(LiveLine)] == [
        "capacitance_pf" if n == "capacitance_f" else n for n in names
    ]
    for r in readings:
        line = LiveLine.of(r)
        assert line.capacitance_pf == pytest.approx(r.capacitance_f * 1e12, rel=1e-15)
        rest = [v for n, v in zip(names, astuple(r), strict=True) if n != "capacitance_f"]
        assert [
            v for n, v in zip(names, astuple(line), strict=True) if n != "capacitance_f"
        ] == rest
    flagged = LiveReading(0.0, None, None, None, None, None, None, "meter:overload", 1e-4)
    assert LiveLine.of(flagged).capacitance_pf is None
    again = VirtualRig("standard", 1, speed_up=100)
    lines = list(live_lines(model, again.lcr, again.clock, count=2, band=False))
    assert len(lines) == 2 and all(isinstance(x, LiveLine) for x in lines)
    assert all(10 < x.capacitance_pf < 1000 for x in lines)
