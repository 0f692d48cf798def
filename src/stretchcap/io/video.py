"""Files that hold many frames: videos (decoded through OpenCV, ``cv2.VideoCapture``) and
multi-page TIFF stacks (decoded through Pillow, one frame per page).

Frame ``k`` of such a file (1-based, the numbering of a frame-time file) is addressed as the
path ``FILE/k`` (``run.avi/12``, ``stack.tif/12``): :func:`stretchcap.io.frames.read_image`
decodes such a path, so the gauges read a video's or a stack's frames as they read a
folder's files. A video's times come from the container (frame index over its frame rate)
or from a frame-time file; a stack's from a frame-time file. Lossy codecs (MJPEG, H.264) are
judged like JPEG frames. A stack is bounded: at most :data:`stretchcap.paper.MAX_STACK_PAGES`
pages, each at most :data:`stretchcap.paper.MAX_IMAGE_PIXELS` (read from the page's header
before it is decoded). A TIFF of one page is an image, not a stack.
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from stretchcap.errors import InputFileError

__all__ = [
    "STACK_SUFFIXES",
    "VIDEO_SUFFIXES",
    "is_stack",
    "is_video",
    "video_frame",
    "video_info",
    "video_member",
]

# FFmpeg, underneath OpenCV, prints its own lines on stderr for a damaged or fake container
# ("EBML header parsing failed", "Truncating packet"), between our notes: quiet (AV_LOG_QUIET)
# unless the user set a level. Read once, when the first capture starts the back end.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

VIDEO_SUFFIXES = (".avi", ".mp4", ".mov", ".mkv")
"""The containers taken for videos (any case of the suffix): AVI, MP4, QuickTime and
Matroska, each decoded by OpenCV's FFmpeg back end."""
STACK_SUFFIXES = (".tif", ".tiff")


def is_video(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a file of many frames: a video (by suffix) or a multi-page TIFF
    stack (:func:`is_stack`); it must exist."""
    p = Path(path)
    return (p.suffix.lower() in VIDEO_SUFFIXES and p.is_file()) or is_stack(p)


def is_stack(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a TIFF file of more than one page (only its headers are read)."""
    p = Path(path)
    if p.suffix.lower() not in STACK_SUFFIXES or not p.is_file():
        return False
    try:
        return _page_count(p) > 1  # a stack over the page limit is one, refused when read
    except InputFileError:
        return False


def _open_stack(path: Path) -> Any:
    """The TIFF file opened by Pillow (headers read; each page's size is checked before it
    is decoded)."""
    import warnings

    from PIL import Image, UnidentifiedImageError

    from stretchcap import paper

    # Pillow's bomb check at our limit, never switched off (another thread may decode a
    # frame meanwhile): a first page over twice the limit is refused even when counting
    Image.MAX_IMAGE_PIXELS = paper.MAX_IMAGE_PIXELS
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            return Image.open(path)
    except Image.DecompressionBombError:
        raise InputFileError(
            path, f"a TIFF page larger than {paper.MAX_IMAGE_PIXELS / 1e6:g} MP: not decoded"
        ) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise InputFileError(path, f"not a readable TIFF stack: {exc}") from None


def _page_count(path: Path) -> int:
    """The pages of a TIFF file, counted once per file version (its size and modification
    time): every page read asks, and counting walks every page's header."""
    st = path.stat()
    return _page_count_of(str(path), st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=256)
def _page_count_of(path: str, size: int, mtime_ns: int) -> int:
    try:
        with _open_stack(Path(path)) as im:
            return int(getattr(im, "n_frames", 1))
    except InputFileError:
        raise
    except (OSError, ValueError, SyntaxError) as exc:
        raise InputFileError(path, f"not a readable TIFF stack: {exc}") from None


def _stack_pages(path: Path) -> int:
    """The page count of a TIFF file, refused beyond :data:`stretchcap.paper.MAX_STACK_PAGES`."""
    from stretchcap import paper

    n = _page_count(path)
    if n > paper.MAX_STACK_PAGES:
        raise InputFileError(
            path, f"a TIFF stack of {n} pages (limit {paper.MAX_STACK_PAGES}): not read"
        )
    return n


def _stack_page(path: Path, k: int) -> np.ndarray:
    """Page ``k`` (1-based) of a TIFF stack, gray (palette and colour pages converted)."""
    from PIL import Image

    from stretchcap import paper

    n = _stack_pages(path)
    if k < 1 or k > n:
        raise InputFileError(path, f"no page {k} in the TIFF stack ({n} pages)")
    with _open_stack(path) as im:
        try:
            im.seek(k - 1)
            w, h = im.size
            if w * h > paper.MAX_IMAGE_PIXELS:
                raise InputFileError(
                    path,
                    f"page {k}: {w} × {h} pixels, more than "
                    f"{paper.MAX_IMAGE_PIXELS / 1e6:g} MP: not decoded",
                )
            if im.mode in ("P", "PA", "RGB", "RGBA", "LA", "1", "CMYK"):
                return np.asarray(im.convert("L"))
            return np.asarray(im)
        except InputFileError:
            raise  # ours, already naming the page
        except (OSError, ValueError, SyntaxError, EOFError) as exc:
            raise InputFileError(path, f"page {k} cannot be decoded: {exc}") from None
        except Image.DecompressionBombError:
            raise InputFileError(
                path, f"page {k}: more than {paper.MAX_IMAGE_PIXELS / 1e6:g} MP: not decoded"
            ) from None


def video_member(path: str | os.PathLike) -> tuple[Path, int] | None:
    """``(video, k)`` for a frame path ``VIDEO/k``, else None."""
    p = Path(path)
    if p.name.isdigit() and is_video(p.parent):
        return p.parent, int(p.name)
    return None


_QUIET = threading.Lock()
_quiet_users = [0, 0]  # [callers inside quiet_opencv, the level to restore after the last]


@contextlib.contextmanager
def quiet_opencv() -> Iterator[None]:
    """OpenCV's own log silenced meanwhile (a damaged TIFF, JPEG or BMP, or a file FFmpeg
    cannot open, is an ``[ERROR]`` or ``[WARN]`` line of OpenCV's on stderr, between our
    notes): the caller says what went wrong in our one line. Threads may overlap: the
    first in sets the level, the last out restores it. Without ``cv2.utils.logging`` (not
    in every OpenCV build: 4.10's wheel) nothing is changed."""
    logging = getattr(cv2.utils, "logging", None)
    if logging is None:
        yield
        return
    with _QUIET:
        if _quiet_users[0] == 0:
            _quiet_users[1] = logging.getLogLevel()
            logging.setLogLevel(logging.LOG_LEVEL_SILENT)
        _quiet_users[0] += 1
    try:
        yield
    finally:
        with _QUIET:
            _quiet_users[0] -= 1
            if _quiet_users[0] == 0:
                logging.setLogLevel(_quiet_users[1])


def _open(path: Path) -> cv2.VideoCapture:
    """The video opened by FFmpeg alone where OpenCV has it (OpenCV's own AVI parser, tried
    after it, prints "Unexpected element" lines on stderr for a damaged file), OpenCV's log
    silenced meanwhile (:func:`quiet_opencv`): a video that cannot be opened is our one
    error line."""
    api = cv2.CAP_FFMPEG if cv2.videoio_registry.hasBackend(cv2.CAP_FFMPEG) else cv2.CAP_ANY
    with quiet_opencv():
        cap = cv2.VideoCapture(str(path), api)
    if not cap.isOpened():
        raise InputFileError(path, "not a video OpenCV can decode")
    return cap


def video_info(path: str | os.PathLike) -> tuple[int, float]:
    """The frame count and frame rate [1/s] the container states (NaN rate when none; a
    TIFF stack: its pages, and no rate)."""
    if is_stack(path):
        return _stack_pages(Path(path)), float("nan")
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
    """Frame ``k`` (1-based) of a video, as OpenCV decodes it (BGR or gray); page ``k`` of
    a TIFF stack."""
    if is_stack(path):
        return _stack_page(Path(path), k)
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
