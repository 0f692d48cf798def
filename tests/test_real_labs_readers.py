"""Issue 11 items 1 and 6: other labs' forms of the same files give the same design results.

One simulated campaign (virtual lab, 2 samples of ``standard``) is analysed as written; each
test rewrites its LCR, Bluehill or frame files into a form other labs write and analyses
again. Expected numbers: the clean run's own ``results.json`` (ν fits, C0, gauge factor,
capacitance fit). Tolerance: 1e-6 relative for lossless forms (the same numbers written
another way); the bootstrap band for lossy ones (JPEG, video, times from a sample interval):
each ν coefficient within 3 of its standard errors, C0 and the capacitance at the largest
strain within the half-width of the capacitance fit's bootstrap band.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import simulate_campaign

# every test analyses a whole campaign rewritten into another lab's files: make test-slow
pytestmark = [pytest.mark.filterwarnings("ignore::UserWarning"), pytest.mark.slow]
SAMPLES = ("standard-1", "standard-2")
LOSSLESS = 1e-6


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    root = tmp_path_factory.mktemp("real_labs")
    campaign = simulate_campaign(
        root / "clean", designs=["standard"], samples=2, seed=11, frame_scale=0.5
    )
    analyze(campaign, root / "clean_out")
    return campaign, _design(root / "clean_out")


def _design(out: Path) -> dict:
    results = json.loads((out / "results.json").read_text())
    assert not results["excluded_samples"], results["excluded_samples"]
    return results["designs"]["standard"]


def _variant(clean: tuple[Path, dict], tmp_path: Path) -> Path:
    copy = tmp_path / "campaign"
    shutil.copytree(clean[0], copy)
    return copy


def _run(campaign: Path) -> dict:
    analyze(campaign, campaign.parent / "out")
    return _design(campaign.parent / "out")


def _numbers(design: dict) -> dict[str, float]:
    out = {
        "c0_pf": design["c0_pf"],
        "gauge_factor": design["gauge_factor"],
        "slope_pf": design["capacitance_fit"]["slope_pf"],
        "at_max_pf": design["capacitance_fit"]["at_max_pf"],
    }
    for ratio in ("nu_w", "nu_t"):
        for form in ("hencky", "cauchy"):
            for k, c in enumerate(design["poisson"][ratio][form]["coefficients"]):
                out[f"{ratio}.{form}[{k}]"] = c
    return out


def _assert_lossless(got: dict, want: dict) -> None:
    a, b = _numbers(got), _numbers(want)
    for key in b:
        assert a[key] == pytest.approx(b[key], rel=LOSSLESS), key


def _assert_in_band(got: dict, want: dict) -> None:
    a, b = _numbers(got), _numbers(want)
    lo, hi = want["capacitance_fit"]["band_at_max_pf"]
    half = (hi - lo) / 2
    assert abs(a["at_max_pf"] - b["at_max_pf"]) <= half
    assert abs(a["c0_pf"] - b["c0_pf"]) <= half
    for ratio in ("nu_w", "nu_t"):
        fit = want["poisson"][ratio]["hencky"]
        for k, se in enumerate(fit["stderr"]):
            key = f"{ratio}.hencky[{k}]"
            assert abs(a[key] - b[key]) <= 3 * se, key


def _lcr(campaign: Path, sample: str) -> pd.DataFrame:
    return pd.read_csv(campaign / sample / "lcr.csv", dtype=str)


def _write(path: Path, lines: list[str]) -> None:
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _add_key(campaign: Path, sample: str, line: str) -> None:
    toml = campaign / "experiment.toml"
    text = toml.read_text()
    anchor = f'lcr = "{sample}/lcr.csv"\n'
    toml.write_text(text.replace(anchor, anchor + line + "\n"))


# ---------------------------------------------------------------------------------------------
# LCR logs


def _rewrite_lcr(campaign: Path, header: str, sep: str, row, preamble=()) -> None:
    for sample in SAMPLES:
        df = _lcr(campaign, sample)
        rows = [row(t, c, d) for t, c, d in zip(df.time_s, df.cp_f, df.d, strict=True)]
        _write(campaign / sample / "lcr.csv", [*preamble, header, *(sep.join(r) for r in rows)])


def _pf(cell: str) -> str:
    return repr(float(cell) * 1e12)


def test_tab_separated(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_lcr(campaign, "Time\tCp\tD", "\t", lambda t, c, d: (t, c, d))
    _assert_lossless(_run(campaign), clean[1])


def test_semicolon_decimal_comma_units_in_header(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    comma = str.maketrans(".", ",")
    _rewrite_lcr(
        campaign,
        "Time [s];Cp [F];Dissipation",
        ";",
        lambda t, c, d: (t.translate(comma), c.translate(comma), d.translate(comma)),
    )
    _assert_lossless(_run(campaign), clean[1])


def test_cp_in_picofarad_after_a_preamble(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    preamble = ("Keysight E4980A", "Function,Cp-D", "Frequency,1000,Hz", "Level,1,V", "")
    _rewrite_lcr(
        campaign, "time (s),Cp [pF],D", ",", lambda t, c, d: (t, _pf(c), d), preamble=preamble
    )
    _assert_lossless(_run(campaign), clean[1])


def test_capacitance_without_unit_read_from_its_magnitude(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_lcr(campaign, "Time,Capacitance,D,Status", ",", lambda t, c, d: (t, _pf(c), d, "0"))
    _assert_lossless(_run(campaign), clean[1])


def test_no_time_column_timed_from_lcr_interval_s(clean, tmp_path):
    # the USB front-panel form: records without times; the frames' clock starts with the log
    campaign = _variant(clean, tmp_path)
    for sample in SAMPLES:
        df = _lcr(campaign, sample)
        t = df.time_s.astype(float).to_numpy()
        _write(
            campaign / sample / "lcr.csv",
            [f"{c},{d},0" for c, d in zip(df.cp_f, df.d, strict=True)],
        )
        frames = pd.read_csv(campaign / sample / "frame_times.csv")
        frames["time_s"] = (frames["time_s"] - t[0]).round(6)
        frames.to_csv(campaign / sample / "frame_times.csv", index=False)
        _add_key(campaign, sample, f"lcr_interval_s = {np.mean(np.diff(t)):.6f}")
    _assert_in_band(_run(campaign), clean[1])


def test_format_table_for_a_log_inference_cannot_read(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_lcr(campaign, "t;Kanal A;Verlust", ";", lambda t, c, d: (t, _pf(c), d))
    with (campaign / "experiment.toml").open("a") as f:
        f.write('\n[formats.bench2]\ncolumns = { "Kanal A" = "cp pF", "Verlust" = "d" }\n')
    for sample in SAMPLES:
        _add_key(campaign, sample, 'lcr_format = "bench2"')
    _assert_lossless(_run(campaign), clean[1])


# ---------------------------------------------------------------------------------------------
# Bluehill


def test_bluehill_units_in_the_header_semicolon_decimal_comma(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    for sample in SAMPLES:
        path = campaign / sample / "tensile.csv"
        lines = path.read_text().splitlines()
        head = lines.index("Time,Extension,Load")
        rows = pd.read_csv(path, skiprows=head, header=0).iloc[1:].astype(float)
        body = [
            f"{t * 1e3:.3f};{x / 1e3:.8f};{f / 1e3:.8f}".replace(".", ",")
            for t, x, f in rows.to_numpy()
        ]
        _write(path, ["Time [ms];Extension [m];Load [kN]", *body])
    _assert_lossless(_run(campaign), clean[1])


# ---------------------------------------------------------------------------------------------
# frames


def _rewrite_frames(campaign: Path, suffix: str, convert, params=()) -> None:
    for sample in SAMPLES:
        folder = campaign / sample / "frames"
        for png in sorted(folder.glob("*.png")):
            image = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
            assert cv2.imwrite(str(png.with_suffix(suffix)), convert(image), list(params))
            png.unlink()
        times = pd.read_csv(campaign / sample / "frame_times.csv")
        times["frame"] = times["frame"].str.replace(".png", suffix)
        times.to_csv(campaign / sample / "frame_times.csv", index=False)


def test_tiff16_frames(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_frames(campaign, ".tif", lambda im: im.astype(np.uint16) * 257)
    _assert_lossless(_run(campaign), clean[1])


def test_bmp_frames_with_a_labview_frame_time_file(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_frames(campaign, ".bmp", lambda im: im)
    for sample in SAMPLES:
        times = pd.read_csv(campaign / sample / "frame_times.csv")
        start = pd.Timestamp("2026-03-02 10:15:00")
        lines = [
            f"{k}\t{(start + pd.Timedelta(seconds=t)).strftime('%Y%m%d-%H%M%S.%f')[:-3]}\t{t}"
            for k, t in enumerate(times["time_s"], start=1)
        ]
        lines += [f"{len(lines) + 1}\t20260302-101600.000\t9999.0"]  # a time after the last frame
        _write(campaign / sample / "frame_times.txt", lines)
        toml = campaign / "experiment.toml"
        toml.write_text(
            toml.read_text().replace(f"{sample}/frame_times.csv", f"{sample}/frame_times.txt")
        )
    _assert_lossless(_run(campaign), clean[1])


def test_jpeg_frames(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _rewrite_frames(campaign, ".jpg", lambda im: im, (cv2.IMWRITE_JPEG_QUALITY, 95))
    _assert_in_band(_run(campaign), clean[1])


def _to_video(campaign: Path, fourcc: str) -> None:
    """Each sample's frames as one ``frames.avi`` (frame k ↔ the k-th PNG), a CSV of numbers."""
    for sample in SAMPLES:
        folder = campaign / sample / "frames"
        pngs = sorted(folder.glob("*.png"))
        size = cv2.imread(str(pngs[0]), cv2.IMREAD_GRAYSCALE).shape[::-1]
        video = campaign / sample / "frames.avi"
        writer = cv2.VideoWriter(
            str(video), cv2.VideoWriter_fourcc(*fourcc), 10.0, size, isColor=False
        )
        for png in pngs:
            writer.write(cv2.imread(str(png), cv2.IMREAD_GRAYSCALE))
        writer.release()
        shutil.rmtree(folder)
        times = pd.read_csv(campaign / sample / "frame_times.csv")
        times["frame"] = range(1, len(times) + 1)
        times.to_csv(campaign / sample / "frame_times.csv", index=False)
        toml = campaign / "experiment.toml"
        toml.write_text(toml.read_text().replace(f'"{sample}/frames"', f'"{sample}/frames.avi"'))


def test_avi_video_lossless(clean, tmp_path):
    campaign = _variant(clean, tmp_path)
    _to_video(campaign, "FFV1")  # FFmpeg's lossless codec
    _assert_lossless(_run(campaign), clean[1])


def test_avi_video_mjpeg(clean, tmp_path):
    # lossy: OpenCV's MJPEG writer moves the gray levels by about 1.6 on average, which moved
    # nu_w's intercept by 0.5 % here (measured); tolerance 1 % (ours), C0 as for JPEG
    campaign = _variant(clean, tmp_path)
    _to_video(campaign, "MJPG")
    got, want = _run(campaign), clean[1]
    a, b = _numbers(got), _numbers(want)
    lo, hi = want["capacitance_fit"]["band_at_max_pf"]
    assert abs(a["c0_pf"] - b["c0_pf"]) <= (hi - lo) / 2
    for ratio in ("nu_w", "nu_t"):
        key = f"{ratio}.hencky[0]"
        assert a[key] == pytest.approx(b[key], rel=0.01), key
