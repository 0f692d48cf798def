"""Videos as frames (:mod:`stretchcap.io.video`): every container of ``VIDEO_SUFFIXES``,
written here by OpenCV's ``VideoWriter``, is recognised wherever a video is (the frame
scan, ``frame_table``, ``init``'s scan) and decoded frame by frame."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from stretchcap import io
from stretchcap.errors import InputFileError
from stretchcap.io.frames import frame_table, read_image, scan_folder
from stretchcap.io.scan import classify
from stretchcap.io.video import VIDEO_SUFFIXES, is_video, video_info

FPS = 10.0
SHAPE = (48, 64)  # rows × columns


def _frames(n: int = 5) -> list[np.ndarray]:
    """Distinct gray frames: a bright bar that moves right, over a gradient."""
    out = []
    for k in range(n):
        image = np.tile(np.linspace(20, 120, SHAPE[1]), (SHAPE[0], 1)).astype(np.uint8)
        image[:, 8 + 8 * k : 16 + 8 * k] = 230
        out.append(image)
    return out


def _write(path: Path, fourcc: str, frames: list[np.ndarray]) -> Path:
    writer = cv2.VideoWriter(
        str(path), cv2.VideoWriter_fourcc(*fourcc), FPS, SHAPE[::-1], isColor=False
    )
    if not writer.isOpened():
        writer.release()
        pytest.skip(f"this OpenCV build cannot write {fourcc} into {path.suffix}")
    for image in frames:
        writer.write(image)
    writer.release()
    if not path.is_file() or path.stat().st_size == 0:
        pytest.skip(f"this OpenCV build wrote no {path.suffix} file with {fourcc}")
    return path


def test_the_containers_are_avi_mp4_mov_and_mkv():
    assert set(VIDEO_SUFFIXES) == {".avi", ".mp4", ".mov", ".mkv"}


@pytest.mark.parametrize("suffix", [".mov", ".mkv", ".MOV"])
@pytest.mark.parametrize("fourcc", ["FFV1", "MJPG"])
def test_a_mov_or_mkv_video_is_read_as_frames(suffix, fourcc, tmp_path):
    frames = _frames()
    video = _write(tmp_path / f"run{suffix}", fourcc, frames)
    assert is_video(video)
    assert video_info(video) == (len(frames), FPS)
    paths = scan_folder(video)
    assert paths == [video / str(k) for k in range(1, len(frames) + 1)]
    for k in (1, 3, 5):
        got = read_image(video / str(k)).astype(int)
        if fourcc == "FFV1":  # lossless: the frame written
            np.testing.assert_array_equal(got, frames[k - 1])
        else:  # MJPEG moves gray levels by a few; the bar stays where it was written
            assert np.abs(got - frames[k - 1]).mean() < 4
            assert int(np.argmax(got.mean(axis=0))) in range(8 * k, 8 + 8 * k)
    table, meta = frame_table(video)  # timed by the container, as an AVI is
    assert meta["layout"] == "container"
    np.testing.assert_allclose(table["time_s"], np.arange(len(frames)) / FPS)
    assert io.frame_paths([video]) == paths
    found = classify(video)  # init's scan takes it for frames
    assert found is not None and found.kind == "frames"
    assert found.metadata["n_frames"] == len(frames)


def test_a_file_named_mkv_that_is_no_video_is_refused_by_name(tmp_path):
    fake = tmp_path / "run.mkv"
    fake.write_bytes(b"not a video at all\n" * 10)
    with pytest.raises(InputFileError, match="run.mkv.*not a video OpenCV can decode"):
        video_info(fake)


@pytest.mark.skipif(
    not hasattr(cv2.utils, "logging"), reason="this OpenCV build has no log control"
)
def test_fake_videos_leave_no_ffmpeg_or_opencv_line_on_stderr(tmp_path):
    # FFmpeg printed "EBML header parsing failed", OpenCV's AVI parser "Unexpected element"
    import subprocess
    import sys

    fakes = []
    for suffix in VIDEO_SUFFIXES:
        fake = tmp_path / f"run{suffix}"
        fake.write_bytes(b"RIFF\x00\x00\x00\x00AVI junk" * 8)
        fakes.append(str(fake / "1"))
    code = (  # what a gauge does with a frame (None: flagged unreadable), in a fresh
        "import sys; from stretchcap.io.frames import read_gray\n"  # process: FFmpeg's log
        "print([read_gray(p) for p in sys.argv[1:]])"  # level is read when it starts
    )
    run = subprocess.run([sys.executable, "-c", code, *fakes], capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert run.returncode == 0 and run.stderr == "", run.stderr
    assert run.stdout.strip() == str([None] * len(fakes))


@pytest.mark.skipif(
    not hasattr(cv2.utils, "logging"), reason="this OpenCV build has no log control"
)
def test_quiet_opencv_silences_while_any_thread_is_inside_and_restores_after_the_last():
    """The frame reader's decoders and the video's open share it; overlapping threads must
    neither leave OpenCV silent for good nor speak while one of them still decodes."""
    import threading

    from stretchcap.io.video import quiet_opencv

    log = cv2.utils.logging
    before = log.getLogLevel()
    inside, leave = threading.Event(), threading.Event()

    def hold():
        with quiet_opencv():
            inside.set()
            leave.wait(10)

    other = threading.Thread(target=hold)
    other.start()
    assert inside.wait(10)
    with quiet_opencv():
        assert log.getLogLevel() == log.LOG_LEVEL_SILENT
    assert log.getLogLevel() == log.LOG_LEVEL_SILENT  # the other thread is still inside
    leave.set()
    other.join(10)
    assert log.getLogLevel() == before
