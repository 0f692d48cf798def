"""Tests of the frame decoder, folder scan and reader, the frame-time files and the gauge table
(real: ../shared/data/imada_ut, mudic_frames)."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import cv2
import numpy as np
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import parse_frame_times, read_frame_times, read_frames
from stretchcap.io.frames import (
    frame_paths,
    gauge_row,
    gauge_table,
    read_array,
    read_gray,
    read_image,
    scan_folder,
)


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
    assert frames[0].image.shape == (200, 250)  # the decoders' lazy imports, not traced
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
        ("picture,when\na.png,1\n", "expected a header frame,time_s", 1),
        ("1\t20230210-133605.792\t-9.886074E-2\n2\t20230210-133605.890\tbad\n", "elapsed", 2),
        ("1\t20231310-133605.792\t0.1\n", "bad time stamp", 1),
    ],
)
def test_bad_frame_times(text, match, line):
    with pytest.raises(InputFileError, match=match) as exc:
        parse_frame_times(text if text else b"")
    if line is not None:
        assert exc.value.line == line


# ---------------------------------------------------------------------------------------------
# the one decoder and the one folder scan


def test_one_decoder_for_reader_and_gauges(tmp_path):
    gray16 = (np.arange(40 * 30, dtype=np.uint16).reshape(40, 30) * 50).astype(np.uint16)
    colour = np.dstack([gray16 // 256, gray16 // 300, gray16 // 400]).astype(np.uint8)
    cv2.imwrite(str(tmp_path / "a16.png"), gray16)
    cv2.imwrite(str(tmp_path / "b_colour.png"), colour)
    (tmp_path / "c_broken.png").write_bytes(b"\x89PNG garbage")
    image = read_image(tmp_path / "a16.png")
    assert image.dtype == np.uint16 and np.array_equal(image, gray16)  # 16 bit kept
    assert np.array_equal(read_gray(tmp_path / "a16.png"), image)
    assert np.array_equal(read_image(tmp_path / "b_colour.png"), read_array(colour))
    assert np.array_equal(read_array(colour), cv2.cvtColor(colour, cv2.COLOR_BGR2GRAY))
    assert np.array_equal(read_array(gray16[..., None]), gray16)
    assert read_array(np.empty((0, 3))) is None and read_array(np.array(["a"])) is None
    assert read_gray(tmp_path / "c_broken.png") is None  # the gauges flag it "unreadable"
    with pytest.raises(InputFileError, match="not a readable image"):
        read_image(tmp_path / "c_broken.png")
    frames = read_frames(tmp_path)
    assert np.array_equal(frames[frames.names.index("a16.png")].image, image)


def test_one_folder_scan(tmp_path):
    for name in ("f_10.png", "f_2.TIF", "f_1.tiff", "notes.txt"):
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "sub").mkdir()
    names = ["f_1.tiff", "f_2.TIF", "f_10.png"]  # natural order, any case of the suffix
    assert [p.name for p in scan_folder(tmp_path)] == names
    assert read_frames(tmp_path).names == names
    extra = tmp_path / "sub" / "x.png"
    extra.write_bytes(b"")
    assert [p.name for p in frame_paths([extra, tmp_path])] == ["x.png", *names]
    with pytest.raises(InputFileError, match="no frames"):
        frame_paths([tmp_path / "sub", _empty(tmp_path / "sub")])
    with pytest.raises(InputFileError, match="not a folder"):
        scan_folder(extra)


def test_gauge_table():
    class Result:
        value_mm, std_mm, rows_used, flags, u_mm = 1.5, 0.01, 40, ("blank", "saturated"), 0.002

    table = gauge_table("thickness", [gauge_row("/x/f_1.png", Result())])
    assert list(table.columns) == [
        "frame",
        "thickness_mm",
        "thickness_std_mm",
        "rows_used",
        "flags",
        "thickness_u_mm",  # appended: the columns before it keep their places (DESIGN.md)
    ]
    assert table.iloc[0].tolist() == ["f_1.png", 1.5, 0.01, 40, "blank;saturated", 0.002]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs")
def test_a_fifo_or_a_device_as_a_frame_is_refused_without_being_read(tmp_path):
    # the audit: `measure width fifo.png` blocked for ever opening the FIFO
    fifo = tmp_path / "f_0001.png"
    os.mkfifo(fifo)
    for path in (fifo, Path("/dev/zero")):
        if not path.exists():
            continue
        with pytest.raises(InputFileError, match="not a regular file"):
            read_image(path)
