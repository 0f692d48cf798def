"""Video files as frame sequences, decoded through OpenCV (``cv2.VideoCapture``).

A video's frame ``k`` (1-based, the numbering of a frame-time file) is addressed as the
path ``VIDEO/k`` (``run.avi/12``): :func:`stretchcap.io.frames.read_image` decodes such a
path, so the gauges read a video's frames as they read a folder's files. Times come from
the container (frame index over its frame rate) or from a frame-time file. Lossy codecs
(MJPEG, H.264) are judged like JPEG frames.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from stretchcap.errors import InputFileError

__all__ = ["VIDEO_SUFFIXES", "is_video", "video_frame", "video_info", "video_member"]

VIDEO_SUFFIXES = (".avi", ".mp4")


def is_video(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a video file (by suffix; it must exist)."""
    p = Path(path)
    return p.suffix.lower() in VIDEO_SUFFIXES and p.is_file()


def video_member(path: str | os.PathLike) -> tuple[Path, int] | None:
    """``(video, k)`` for a frame path ``VIDEO/k``, else None."""
    p = Path(path)
    if p.name.isdigit() and is_video(p.parent):
        return p.parent, int(p.name)
    return None


def _open(path: Path) -> cv2.VideoCapture:
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InputFileError(path, "not a video OpenCV can decode")
    return cap


def video_info(path: str | os.PathLike) -> tuple[int, float]:
    """The frame count and frame rate [1/s] the container states (NaN rate when none)."""
    cap = _open(Path(path))
    try:
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        fps = float(cap.get(cv2.CAP_PROP_FPS))
    finally:
        cap.release()
    if count <= 0:
        raise InputFileError(path, "a video without frames")
    return count, fps if fps > 0 else float("nan")


def video_frame(path: str | os.PathLike, k: int) -> np.ndarray:
    """Frame ``k`` (1-based) of a video, as OpenCV decodes it (BGR or gray)."""
    cap = _open(Path(path))
    try:
        if k < 1 or k > int(cap.get(cv2.CAP_PROP_FRAME_COUNT)):
            raise InputFileError(path, f"no frame {k} in the video")
        cap.set(cv2.CAP_PROP_POS_FRAMES, k - 1)
        ok, image = cap.read()
    finally:
        cap.release()
    if not ok or image is None:
        raise InputFileError(path, f"frame {k} cannot be decoded")
    return np.asarray(image)
