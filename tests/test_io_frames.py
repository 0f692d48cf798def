"""Tests of the frame reader and the frame-time files (real: ../shared/data/imada_ut, mudic_frames)."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import cv2
import numpy as np
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import parse_frame_times, read_frame_times, read_frames


def test_imada_frame_times_labview():
    df, md = read_frame_times(shared_data("imada_ut", "img_png/_image_times.txt"))
    assert md["layout"] == "labview" and len(df) == 153  # SOURCE.md: 153 rows
    assert df["frame"].iloc[0] == 1 and df["frame"].iloc[-1] == 153
    assert_allclose(df["time_s"].iloc[[0, 143, 152]], [-9.886074e-2, 16.322, 17.207], atol=1e-3)
    assert str(df["timestamp"].iloc[0]) == "2023-02-10 13:36:05.792000"


def test_imada_frames_palette_png_matched_by_number():
    times, _ = read_frame_times(shared_data("imada_ut", "img_png/_image_times.txt"))
    frames = read_frames(shared_data("imada_ut", "img_png"), times)
    assert len(frames) == 144 and len(frames.unmatched_times) == 9  # rows 145-153 have no PNG
    first = frames[0]
    assert first.name == "Cam_00001.png" and first.image.shape == (280, 600)
    assert first.image.dtype == np.uint8 and first.image.ndim == 2
    # SOURCE.md: intensities (not palette indices) are multiples of 17
    assert np.all(np.unique(first.image) % 17 == 0)
    assert_allclose(frames[143].time_s, 16.322, atol=1e-3)
    assert frames[10:12].names == ["Cam_00011.png", "Cam_00012.png"]


def test_mudic_palette_tiff_gray():
    frames = read_frames(shared_data("mudic_frames", "ut_151.tif").parent)
    assert frames.names[0] == "ut_151.tif" and np.isnan(frames[0].time_s)
    img = frames[0].image
    assert img.shape == (2050, 871) and img.dtype == np.uint8
    assert img.min() == 26 and img.max() == 255  # SOURCE.md: values 26–255


@pytest.fixture
def folder(tmp_path):
    rng = np.random.default_rng(7)
    for i in (0, 1, 2, 10):  # natural order puts 10 last
        cv2.imwrite(
            str(tmp_path / f"frame_{i}.png"), rng.integers(0, 255, (20, 30), dtype=np.uint8)
        )
    cv2.imwrite(str(tmp_path / "deep.tif"), np.full((8, 9), 40000, dtype=np.uint16))
    (tmp_path / "notes.txt").write_text("not a frame")
    return tmp_path


def test_natural_order_16_bit_and_csv_times(folder):
    (folder / "frame_times.csv").write_text(
        "frame,time_s\ndeep,0.5\nframe_0.png,1.0\nframe_1.png,1.5\nframe_2.png,2.0\nframe_10.png,6.0\n"
    )
    frames = read_frames(folder, folder / "frame_times.csv")
    assert frames.names == ["deep.tif", "frame_0.png", "frame_1.png", "frame_2.png", "frame_10.png"]
    assert_allclose(frames.times_s, [0.5, 1.0, 1.5, 2.0, 6.0])
    deep = frames[0].image
    assert deep.dtype == np.uint16 and deep.max() == 40000
    table = frames.table()
    assert list(table.columns) == ["frame", "time_s"] and len(table) == 5


def test_explicit_paths_and_time_list(folder):
    paths = [folder / "frame_10.png", folder / "frame_0.png"]
    frames = read_frames(paths, [3.0, 4.0])
    assert frames.names == ["frame_10.png", "frame_0.png"] and frames[1].time_s == 4.0
    with pytest.raises(StretchcapError, match="1 values for 2 frames"):
        read_frames(paths, [1.0])


def test_memory_does_not_grow_with_frames(tmp_path):
    img = np.zeros((200, 250), dtype=np.uint8)
    for i in range(40):
        cv2.imwrite(str(tmp_path / f"f{i:03d}.png"), img)
    frames = read_frames(tmp_path)
    tracemalloc.start()
    for frame in frames:
        assert frame.image.shape == (200, 250)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # 40 frames of 50 kB each would be 2 MB if kept; a lazy reader holds about one
    assert peak < 10 * img.nbytes


def test_missing_time_and_bad_images(folder):
    times, _ = parse_frame_times("frame,time_s\nframe_0.png,1.0\n")
    with pytest.raises(InputFileError, match="no time for frame"):
        read_frames(folder, times)
    (folder / "broken.png").write_bytes(b"\x89PNG garbage")
    frames = read_frames(folder)
    with pytest.raises(InputFileError, match="broken.png: not a readable image"):
        frames[frames.names.index("broken.png")]
    with pytest.raises(InputFileError, match="no frames"):
        read_frames(_empty(folder))
    with pytest.raises(InputFileError, match="not found"):
        read_frames([folder / "nope.png"])


def _empty(folder: Path) -> Path:
    empty = folder / "empty"
    empty.mkdir()
    return empty


@pytest.mark.parametrize(
    ("text", "match", "line"),
    [
        ("", "empty file", None),
        ("frame,time_s\n", "no frame times", 1),
        ("frame,time_s\na.png,1\nb.png,1\n", "time repeats", 3),
        ("frame,time_s\na.png,2\nb.png,1\n", "time goes back", 3),
        ("frame,time_s\na.png,1\na.png,2\n", "listed twice", 3),
        ("frame,time_s\na.png,x\n", "a name and a number", 2),
        ("name,t\na.png,1\n", "expected a header frame,time_s", 1),
        ("1\t20230210-133605.792\t-9.886074E-2\n2\t20230210-133605.890\tbad\n", "elapsed", 2),
        ("1\t20231310-133605.792\t0.1\n", "bad time stamp", 1),
    ],
)
def test_bad_frame_times(text, match, line):
    with pytest.raises(InputFileError, match=match) as exc:
        parse_frame_times(text if text else b"")
    if line is not None:
        assert exc.value.line == line
