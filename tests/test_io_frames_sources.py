"""Frame sources of other labs (issue 25): a multi-page TIFF stack, frame times in the file
names, frame-time headers other than ``frame,time_s``, and frames numbered without zero
padding, each made from a simulated campaign's frames and resolved by the one function
``analyze`` uses (:func:`stretchcap.io.frames.frame_table`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from conftest import copy_of
from stretchcap import io, paper
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io.frames import frame_table, frame_times_from_names, read_frames, read_image
from stretchcap.io.video import is_stack, is_video


def _frames(campaign: Path, sample: str = "standard-1") -> tuple[list[Path], pd.DataFrame]:
    times = pd.read_csv(campaign / sample / "frame_times.csv")
    return [campaign / sample / "frames" / f for f in times["frame"]], times


def write_stack(pngs: list[Path], path: Path) -> Path:
    """The frames as the pages of one TIFF file, in order (Pillow, lossless)."""
    pages = [Image.open(p) for p in pngs]
    pages[0].save(path, save_all=True, append_images=pages[1:])
    return path


def test_a_tiff_stack_is_one_frame_per_page(small_campaign, tmp_path):
    pngs, times = _frames(small_campaign)
    stack = write_stack(pngs, tmp_path / "frames.tif")
    assert is_stack(stack) and is_video(stack)
    assert not is_stack(pngs[0]) and not is_stack(write_stack(pngs[:1], tmp_path / "one.tif"))
    frames = read_frames(stack)
    assert len(frames) == len(pngs)
    for k in (0, len(pngs) // 2, len(pngs) - 1):
        np.testing.assert_array_equal(frames[k].image, read_image(pngs[k]))
    numbered = tmp_path / "times.csv"  # a stack's frames are named by number
    times.assign(frame=range(1, len(times) + 1)).to_csv(numbered, index=False)
    table, _ = frame_table(stack, numbered)
    assert list(table["frame"]) == [str(k) for k in range(1, len(pngs) + 1)]
    np.testing.assert_allclose(table["time_s"], times["time_s"])
    np.testing.assert_array_equal(read_image(stack / table["frame"].iloc[3]), read_image(pngs[3]))


def test_a_campaign_naming_a_tiff_stack_finds_it(small_campaign, tmp_path):
    root = copy_of(small_campaign, tmp_path / "c")
    pngs, times = _frames(root)
    write_stack(pngs, root / "standard-1" / "frames.tif")
    times.assign(frame=range(1, len(times) + 1)).to_csv(
        root / "standard-1" / "frame_times.csv", index=False
    )
    toml = root / "experiment.toml"
    toml.write_text(toml.read_text().replace('"standard-1/frames"', '"standard-1/frames.tif"'))
    campaign, _ = io.read_manifest(root)  # not "missing" any more
    assert campaign.samples[0].frames.name == "frames.tif"


def test_init_scan_takes_a_tiff_stack_for_frames(small_campaign, tmp_path):
    from stretchcap.io.scan import classify

    pngs, _ = _frames(small_campaign)
    found = classify(write_stack(pngs, tmp_path / "s1_frames.tif"))
    assert found is not None and found.kind == "frames"
    assert found.metadata == {"n_frames": len(pngs), "first": "1"}


def test_a_tiff_stack_is_bounded(small_campaign, tmp_path, monkeypatch):
    pngs, _ = _frames(small_campaign)
    stack = write_stack(pngs[:3], tmp_path / "s.tif")
    monkeypatch.setattr(paper, "MAX_STACK_PAGES", 2)
    assert is_stack(stack)  # a stack, refused when read
    with pytest.raises(InputFileError, match=r"a TIFF stack of 3 pages \(limit 2\)"):
        io.video.video_info(stack)
    monkeypatch.setattr(paper, "MAX_STACK_PAGES", 3)
    monkeypatch.setattr(paper, "MAX_IMAGE_PIXELS", 10)
    with pytest.raises(InputFileError, match="MP: not decoded"):
        read_image(stack / "2")


def test_frame_times_from_the_file_names(small_campaign, tmp_path):
    pngs, times = _frames(small_campaign)
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, (png, t) in enumerate(zip(pngs, times["time_s"], strict=True)):
        (folder / f"cam_{k:03d}_{t:.3f}s.png").write_bytes(png.read_bytes())
    table, meta = frame_table(folder)  # no frame-time file: the default pattern
    assert meta["layout"] == "names" and meta["pattern"] == paper.FRAME_TIME_PATTERN
    np.testing.assert_allclose(table["time_s"], times["time_s"], atol=5e-4)
    assert len(read_frames(folder, table)) == len(pngs)
    other = tmp_path / "other"
    other.mkdir()
    for k, t in enumerate(times["time_s"][:3]):
        (other / f"img{k}_t={t * 1000:.0f}ms.png").write_bytes(pngs[k].read_bytes())
    mine, _ = frame_times_from_names(other, r"t=(?P<t>\d+)ms")
    np.testing.assert_allclose(mine["time_s"] / 1000, times["time_s"][:3], atol=1e-6)
    with pytest.raises(InputFileError, match=r"frame 'img0_t=.*: no time in its name"):
        frame_times_from_names(other)  # the default pattern finds no 's' after a number
    with pytest.raises(StretchcapError, match="needs a group named t"):
        frame_times_from_names(other, r"\d+ms")


@pytest.mark.parametrize(
    ("header", "scale"),
    [("frame,time_s", 1.0), ("file,t", 1.0), ("filename;time", 1.0), ("image\ttime_ms", 1e3)],
)
def test_frame_time_header_variants(header, scale, small_campaign, tmp_path):
    _, times = _frames(small_campaign)
    sep = next(c for c in (";", "\t", ",") if c in header)
    rows = [f"{f}{sep}{t * scale!r}" for f, t in zip(times["frame"], times["time_s"], strict=True)]
    path = tmp_path / "times.txt"
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    table, _ = io.read_frame_times(path)
    assert list(table["frame"]) == list(times["frame"])
    np.testing.assert_allclose(table["time_s"], times["time_s"], rtol=1e-12)


@pytest.mark.parametrize("layout", ["labview", "csv-numbers"])
def test_unpadded_frame_numbers_resolve_to_the_files_in_natural_order(
    layout, small_campaign, tmp_path
):
    pngs, times = _frames(small_campaign)
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, png in enumerate(pngs, start=1):  # f1.png ... f10.png ...: f10 sorts after f9
        (folder / f"f{k}.png").write_bytes(png.read_bytes())
    path = tmp_path / "times.txt"
    if layout == "labview":
        path.write_text("".join(f"{k}\t20260302-101500.000\t{t!r}\n"
                                for k, t in enumerate(times["time_s"], start=1)))  # fmt: skip
    else:
        times.assign(frame=range(1, len(times) + 1)).to_csv(path, index=False)
    table, meta = frame_table(folder, path)
    assert meta["numbered"]
    assert list(table["frame"]) == [f"f{k}.png" for k in range(1, len(pngs) + 1)]
    assert io.frame_paths([folder / f for f in table["frame"]])  # what check opens: all there
    np.testing.assert_array_equal(read_image(folder / table["frame"].iloc[9]), read_image(pngs[9]))


_N = 12
_NAMINGS = {  # name of frame k (1-based), and the number its line in the time file has
    "unpadded": ([f"f{k}.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "padded": ([f"Cam_{k:05d}.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "a number and a time": (
        [f"img_{k:04d}_t{2.5 * k}s.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "two numbers": ([f"s3_frame_{k}.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "counted from 0": ([f"frame_{k - 1:04d}.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "no numbers": ([f"shot_{chr(96 + k)}.png" for k in range(1, _N + 1)], range(1, _N + 1)),
    "a frame deleted": (  # Cam_00005.png gone: the others keep their own lines
        [f"Cam_{k:05d}.png" for k in range(1, _N + 1) if k != 5],
        [k for k in range(1, _N + 1) if k != 5]),
}  # fmt: skip


@pytest.mark.parametrize("layout", ["labview", "csv-numbers"])
@pytest.mark.parametrize("naming", list(_NAMINGS))
def test_a_frame_given_by_number_is_the_same_file_on_both_paths(naming, layout, tmp_path):
    # read_frames(folder, table) matched the last number in a name, frame_table the rank in
    # natural order: one rule now (frame_numbers), and both paths give each file its line
    names, lines = _NAMINGS[naming]
    folder = tmp_path / "frames"
    folder.mkdir()
    for name in names:
        (folder / name).write_bytes(b"")  # never decoded: the names are what is matched
    times = {k: 0.5 * k + 0.01 * k**2 for k in range(1, _N + 3)}  # 2 lines past the last
    path = tmp_path / "times.txt"
    if layout == "labview":
        path.write_text("".join(f"{k}\t20260302-101500.000\t{t!r}\n" for k, t in times.items()))
    else:
        path.write_text("frame,time_s\n" + "".join(f"{k},{t!r}\n" for k, t in times.items()))
    want = {name: times[k] for name, k in zip(names, lines, strict=True)}
    resolved, meta = frame_table(folder, path)  # check's and analyze's path
    assert meta["numbered"] and meta["unmatched"] == len(times) - len(names)
    assert dict(zip(resolved["frame"], resolved["time_s"], strict=True)) == want
    table, _ = io.read_frame_times(path)  # the library's path, a table of numbers
    lazy = read_frames(folder, table)
    assert dict(zip(lazy.names, lazy.times_s, strict=True)) == want
