"""Camera frames: the one image decoder, the one folder scan, frame sequences, frame times.

* :func:`read_image` decodes a PNG/TIFF (8 or 16 bit, gray, palette or colour), BMP or
  JPEG, or frame ``k`` of a video (the path ``VIDEO/k``, :mod:`stretchcap.io.video`) to a 2-D
  gray array (:func:`read_gray`: None instead of an error, for the gauges);
  :func:`read_array` turns an in-memory image into gray the same way.
* :func:`scan_folder` lists a folder's frames in natural order; :func:`frame_paths`
  expands a list of files and folders.
* :func:`read_frames` streams a folder's frames lazily with their times.
* :func:`gauge_table` shapes gauge results as the table ``stretchcap measure`` writes.

Frame-time layouts (detected):

``csv``
    The virtual lab's ``frame,time_s`` with a header: the frame's file name and the host
    time [s].
``labview``
    A TAB-separated file without header, ``number<TAB>YYYYMMDD-HHMMSS.mmm<TAB>elapsed``, as
    the LabVIEW capture of the Imada set writes it (``_image_times.txt``): ``frame`` is the
    1-based frame number; ``time_s`` is the elapsed column; ``timestamp`` the wall clock
    (no time zone). The file may list more times than there are frames. Given the frames
    (a folder or a video), frame number ``k`` becomes the name of the file numbered ``k``
    (:func:`frame_numbers`, the one rule), and times that number no frame are left out
    (``metadata["unmatched"]``).

A frame given by number (the LabVIEW file's, or a CSV's whole numbers) is the file whose
name carries that number, by :func:`frame_numbers` alone: the last whole number of the
name outside a time in it (``Cam_00012.png`` → 12, ``f7.png`` → 7, ``img_0001_t12.5s.png``
→ 1, a video's or a stack's frame ``FILE/k`` → ``k``; names counted from 0 are counted from
1 when the file's numbers have no 0); where the names do not each carry a number of their
own, the k-th file in natural order.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, overload

import cv2
import numpy as np

if TYPE_CHECKING:  # pandas is imported where it is used: a gauging worker never needs it
    import pandas as pd

from stretchcap._files import open_regular
from stretchcap.errors import InputFileError, InputReadError, StretchcapError
from stretchcap.io._common import Source, check_times, decode, quote, read_bytes
from stretchcap.io.png_chunks import png_damage, png_pixels
from stretchcap.io.video import (
    is_stack,
    is_video,
    quiet_opencv,
    video_frame,
    video_info,
    video_member,
)

__all__ = [
    "IMAGE_SUFFIXES",
    "Frame",
    "FrameSequence",
    "frame_numbers",
    "frame_paths",
    "frame_table",
    "frame_times_from_names",
    "gauge_row",
    "gauge_table",
    "natural_key",
    "parse_frame_times",
    "read_array",
    "read_frame_times",
    "read_frames",
    "read_gray",
    "read_image",
    "scan_folder",
]

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg")
_LABVIEW = re.compile(r"^\s*(\d+)\t(\d{8}-\d{6}(?:\.\d+)?)\t(\S+)\s*$")


class Frame(NamedTuple):
    """One decoded frame: file name, time [s] (NaN when unknown), 2-D gray image."""

    name: str
    time_s: float
    image: np.ndarray


def natural_key(text: str) -> list[Any]:
    """Sort key that orders ``frame_2`` before ``frame_10``."""
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", text)]


# ---------------------------------------------------------------------------------------------
# the one image decoder


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Decode one image to a 2-D gray array, keeping its bit depth (uint8 or uint16).

    OpenCV decodes (``IMREAD_UNCHANGED``, so 16-bit stays 16-bit; palette PNG/TIFF
    expanded); colour images become gray (:func:`read_array`). Files OpenCV cannot decode
    are tried with Pillow (palette TIFFs and the like), converted with ``convert("L")`` for
    palette and colour images so that intensities, not palette indices, come back.

    The size is read from the header first (Pillow reads only the header on open): an
    image over :data:`stretchcap.paper.MAX_IMAGE_PIXELS` is refused and never decoded.

    Raises
    ------
    InputFileError
        A file that cannot be read or decoded as a gray or colour image, or too large.
    """
    path = Path(path)
    member = video_member(path)
    if member is not None:
        frame = read_array(video_frame(*member))
        if frame is None:
            raise InputFileError(path, "not a readable video frame")
        return frame
    try:
        with open_regular(path) as fh:  # a regular file, size-capped: a FIFO never blocks
            data = fh.read()  # bytes: Pillow's header check reads them without a copy
    except OSError as exc:
        raise InputReadError(path, f"cannot read frame: {exc.strerror or exc}") from None
    _check_pixels(path, data)
    # a damaged PNG (cut short, a bad CRC, a bad header): libpng would print "libpng error:
    # ..." on stderr, between our notes; named here instead, never decoded; a sound one is
    # decoded from its pixel chunks only (libpng warns about an odd colour profile, say)
    damage = png_damage(data)
    if damage is not None:
        raise InputFileError(path, f"not a readable image: a damaged PNG, {damage}")
    buffer = png_pixels(np.frombuffer(data, dtype=np.uint8))
    with quiet_opencv():  # a damaged TIFF, JPEG or BMP: our one line, not libtiff's
        image = cv2.imdecode(buffer, cv2.IMREAD_UNCHANGED) if buffer.size else None
    if image is None:
        image = _read_pillow(path)
    gray = read_array(image)
    if gray is None:
        raise InputFileError(path, f"not a readable image: shape {image.shape}, {image.dtype}")
    return gray


def read_gray(path: str | os.PathLike) -> np.ndarray | None:
    """:func:`read_image`, or None for a file that cannot be read (truncated, not an image).

    The gauges take None as an "unreadable" frame and flag it instead of raising.
    """
    try:
        return read_image(path)
    except InputFileError:
        return None


def read_array(image: np.ndarray) -> np.ndarray | None:
    """A 2-D gray view of ``image`` (one channel taken, BGR/BGRA converted).

    None if it is not an image array (not 2-D after conversion, empty, not numeric).
    """
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    elif image.ndim == 3 and image.shape[2] in (3, 4):
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        image = cv2.cvtColor(image, code)
    if image.ndim != 2 or image.size == 0 or image.dtype.kind not in "uif":
        return None
    return image


def _check_pixels(path: Path, buffer: bytes) -> None:
    """Refuse an image whose header declares more than MAX_IMAGE_PIXELS (a decompression
    bomb) before any decoder runs; a file Pillow cannot identify is left to the decoders."""
    import io as _io
    import warnings

    from PIL import Image, UnidentifiedImageError

    from stretchcap import paper

    Image.MAX_IMAGE_PIXELS = paper.MAX_IMAGE_PIXELS
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(_io.BytesIO(buffer)) as im:
                size = im.size
    except Image.DecompressionBombError:
        raise InputFileError(
            path, f"image larger than {paper.MAX_IMAGE_PIXELS / 1e6:g} MP: not decoded"
        ) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        return
    if size[0] * size[1] > paper.MAX_IMAGE_PIXELS:
        raise InputFileError(
            path,
            f"image of {size[0]} × {size[1]} pixels, more than "
            f"{paper.MAX_IMAGE_PIXELS / 1e6:g} MP: not decoded",
        )


def _read_pillow(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            if im.mode in ("P", "PA", "RGB", "RGBA", "LA", "1", "CMYK"):
                return np.asarray(im.convert("L"))
            return np.asarray(im)
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise InputFileError(path, f"not a readable image: {exc}") from None


# ---------------------------------------------------------------------------------------------
# the one folder scan


def scan_folder(folder: str | os.PathLike) -> list[Path]:
    """The frames of a folder: its image files in natural order (``frame_2`` first); of a
    video: its frames ``VIDEO/1`` ... ``VIDEO/N``.

    Raises
    ------
    InputFileError
        Not a folder, or a folder without frames.
    """
    folder = Path(folder)
    if is_video(folder):
        count, _ = video_info(folder)
        return [folder / str(k) for k in range(1, count + 1)]
    if not folder.is_dir():
        raise InputFileError(folder, "not a folder of frames")
    paths = sorted(
        (p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES),
        key=lambda p: natural_key(p.name),
    )
    if not paths:
        raise InputFileError(folder, f"no frames ({', '.join(IMAGE_SUFFIXES)}) in folder")
    return paths


def frame_paths(items: Iterable[str | os.PathLike]) -> list[Path]:
    """Expand frame arguments: files as given, folders to their frames (:func:`scan_folder`).

    Raises
    ------
    InputFileError
        For a path that does not exist, or a folder without frames.
    """
    out: list[Path] = []
    for item in items:
        path = Path(item)
        if path.is_dir() or is_video(path):
            out.extend(scan_folder(path))
        elif path.exists() or video_member(path) is not None:
            out.append(path)
        else:
            raise InputFileError(path, "frame not found (no such file)")
    return out


# ---------------------------------------------------------------------------------------------
# gauge results as a table (the CSV of `stretchcap measure`)


class _Gauged(Protocol):
    """What a gauge result gives its row (:class:`stretchcap.imaging.GaugeResult`)."""

    @property
    def value_mm(self) -> float: ...
    @property
    def std_mm(self) -> float: ...
    @property
    def rows_used(self) -> int: ...
    @property
    def flags(self) -> tuple[str, ...]: ...
    @property
    def u_mm(self) -> float: ...


GaugeRow = tuple[str, float, float, int, str, float]


def gauge_row(path: str | os.PathLike, result: _Gauged) -> GaugeRow:
    """One frame's row: file name, value [mm], its row spread [mm], rows used, flags (";"),
    the value's standard uncertainty [mm]."""
    return (
        Path(path).name,
        result.value_mm,
        result.std_mm,
        result.rows_used,
        ";".join(result.flags),
        result.u_mm,
    )


def gauge_table(
    kind: str, rows: Iterable[GaugeRow], u_sys: Sequence[float] | np.ndarray | None = None
) -> pd.DataFrame:
    """Rows of :func:`gauge_row` as the table
    ``frame, KIND_mm, KIND_std_mm, rows_used, flags, KIND_u_mm`` (the random part of the
    value's standard uncertainty), and with ``u_sys`` (one per row [mm]) ``KIND_u_sys_mm``,
    its systematic part."""
    import pandas as pd

    columns = ["frame", f"{kind}_mm", f"{kind}_std_mm", "rows_used", "flags", f"{kind}_u_mm"]
    table = pd.DataFrame(list(rows), columns=columns)
    if u_sys is not None:
        table[f"{kind}_u_sys_mm"] = np.asarray(u_sys, dtype=float)
    return table


class FrameSequence(Sequence[Frame]):
    """Frames decoded one at a time when indexed or iterated; nothing is cached.

    Attributes
    ----------
    paths : list of Path
        The image files, in order.
    times_s : numpy.ndarray
        Time of each frame [s], NaN where none was given.
    unmatched_times : pandas.DataFrame
        Rows of the frame-time table that match no image (e.g. 153 times for 144 frames).
    """

    def __init__(
        self,
        paths: Sequence[Path],
        times_s: np.ndarray,
        unmatched_times: pd.DataFrame | None = None,
    ) -> None:
        import pandas as pd

        self.paths = list(paths)
        self.times_s = np.asarray(times_s, dtype=float)
        self.unmatched_times = unmatched_times if unmatched_times is not None else pd.DataFrame()

    def __len__(self) -> int:
        return len(self.paths)

    @overload
    def __getitem__(self, index: int) -> Frame: ...
    @overload
    def __getitem__(self, index: slice) -> FrameSequence: ...
    def __getitem__(self, index: int | slice) -> Frame | FrameSequence:
        if isinstance(index, slice):
            return FrameSequence(self.paths[index], self.times_s[index], self.unmatched_times)
        path = self.paths[index]
        return Frame(path.name, float(self.times_s[index]), read_image(path))

    def __iter__(self) -> Iterator[Frame]:
        for i in range(len(self)):
            yield self[i]

    @property
    def names(self) -> list[str]:
        """File names of the frames."""
        return [p.name for p in self.paths]

    def table(self) -> pd.DataFrame:
        """``frame`` (file name) and ``time_s`` of every frame, without decoding any."""
        import pandas as pd

        return pd.DataFrame({"frame": self.names, "time_s": self.times_s})


def read_frames(
    folder_or_paths: str | os.PathLike | Iterable[str | os.PathLike],
    times: pd.DataFrame | str | os.PathLike | Sequence[float] | None = None,
) -> FrameSequence:
    """A lazy sequence of the frames in a folder (or a list of files), with their times.

    Parameters
    ----------
    folder_or_paths : path-like or iterable of path-like
        A folder (its PNG/TIFF files, in natural order: ``frame_2`` before ``frame_10``),
        or image files in the order given.
    times : DataFrame, path-like or sequence of float, optional
        Frame times [s]: a table with ``frame`` and ``time_s`` (as :func:`read_frame_times`
        returns; frame names match file names with or without suffix, frame numbers match
        the number each file name carries, :func:`frame_numbers`), a frame-time file, or
        one time per frame.

    Returns
    -------
    FrameSequence
        Indexing or iterating yields :class:`Frame` ``(name, time_s, image)``, decoded on
        demand, so memory does not grow with the number of frames.

    Raises
    ------
    InputFileError
        No images in the folder, a frame with no time in the table, a time count that
        differs from the frame count.
    """
    import pandas as pd

    if isinstance(folder_or_paths, str | os.PathLike):
        paths = scan_folder(folder_or_paths)
    else:
        paths = frame_paths(folder_or_paths)
    if (
        times is None
        and isinstance(folder_or_paths, str | os.PathLike)
        and is_video(folder_or_paths)
    ):
        _, fps = video_info(folder_or_paths)  # the container's times: index over frame rate
        return FrameSequence(paths, np.arange(len(paths)) / fps)
    if times is None:
        return FrameSequence(paths, np.full(len(paths), np.nan))
    if isinstance(times, str | os.PathLike):
        times, _ = read_frame_times(times)
    if not isinstance(times, pd.DataFrame):
        values = np.asarray(times, dtype=float)
        if values.shape != (len(paths),):
            raise StretchcapError(f"times: {values.size} values for {len(paths)} frames")
        return FrameSequence(paths, values)
    return _match_times(paths, times)


def _match_times(paths: list[Path], times: pd.DataFrame) -> FrameSequence:
    if not {"frame", "time_s"} <= set(times.columns):
        raise StretchcapError(f"times: need columns frame and time_s, got {list(times.columns)}")
    by_number = _given_by_number(times["frame"], [p.name for p in paths])
    keys: list[Any]  # frame numbers, or file names and stems
    lookup: dict[Any, float]
    if by_number:
        numbers = times["frame"].astype(str).astype(int)
        keys = frame_numbers([p.name for p in paths], numbers)
        lookup = dict(zip(numbers, times["time_s"], strict=True))
    else:
        keys = [p.name for p in paths]
        lookup = {}
        for frame, t in zip(times["frame"].astype(str), times["time_s"], strict=True):
            lookup[frame] = lookup[Path(frame).stem] = t
        keys = [p.name if p.name in lookup else p.stem for p in paths]
    missing = [p.name for p, k in zip(paths, keys, strict=True) if k not in lookup]
    if missing:
        raise InputFileError(
            paths[0].parent,
            f"no time for frame(s) {', '.join(missing[:5])}"
            + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""),
        )
    used = set(keys)
    unmatched = times[~times["frame"].map(lambda f: f in used or Path(str(f)).stem in used)]
    return FrameSequence(paths, np.array([lookup[k] for k in keys], dtype=float), unmatched)


def _given_by_number(listed: pd.Series, names: Sequence[str]) -> bool:
    """Whether a frame-time table gives its frames by number (:func:`frame_numbers`): whole
    numbers (the LabVIEW file's, or a CSV's) that name no file of the frames."""
    import pandas as pd

    if pd.api.types.is_integer_dtype(listed):
        return True
    text = listed.astype(str)
    return bool(text.str.fullmatch(r"\d+").all()) and not set(text) & set(names)


def frame_numbers(names: Sequence[str], listed: Iterable[int] = ()) -> list[int]:
    """The number of each frame, as a frame-time file numbers frames: the one rule for a
    frame given by number (:func:`read_frames` with a table of numbers, and
    :func:`frame_table` through :func:`read_frame_times`).

    A frame's number is the one its file name carries: the last whole number of the name's
    stem outside a time in it (a match of :data:`stretchcap.paper.FRAME_TIME_PATTERN`):
    ``Cam_00012.png`` → 12, ``f7.png`` → 7 (no zero padding needed), ``img_0001_t12.5s.png``
    → 1, ``s3_frame_12.png`` → 12, a video's or a stack's frame ``FILE/k`` (name ``k``) →
    ``k``. The number, not the rank, ties a file to its line: a frame deleted from the
    folder leaves the others on their own times. Names counted from 0 (``frame_0000.png``,
    a loop counter) are counted from 1 when the time file's numbers (``listed``) have no 0,
    as a frame-time file counts (1 = the first frame). Where the names do not each carry a
    number of their own (one without, two alike), the numbers are the ranks instead,
    1-based, in the order given (a folder's: natural order).

    Parameters
    ----------
    names : sequence of str
        The frames' file names, in order.
    listed : iterable of int, optional
        The frame numbers of the frame-time file.
    """
    from stretchcap import paper

    time_in_name = re.compile(paper.FRAME_TIME_PATTERN)
    carried: list[int] = []
    for name in names:
        numbers = re.findall(r"\d+", time_in_name.sub(" ", Path(name).stem))
        if not numbers:
            return list(range(1, len(names) + 1))
        carried.append(int(numbers[-1]))
    if len(set(carried)) < len(carried):
        return list(range(1, len(names) + 1))
    from_zero = bool(carried) and min(carried) == 0 and 0 not in {int(k) for k in listed}
    return [k + 1 for k in carried] if from_zero else carried


def read_frame_times(
    path: Source, frames: str | os.PathLike | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a frame-time file (``frame,time_s`` CSV or the LabVIEW TAB file).

    Parameters
    ----------
    path : path-like
        The frame-time file.
    frames : path-like, optional
        The frames' folder or video: LabVIEW frame numbers become the frames' names
        (module docstring).

    Returns
    -------
    data : pandas.DataFrame
        ``frame`` (file name, or 1-based number for LabVIEW files), ``time_s`` [s], and for
        LabVIEW files ``timestamp`` (wall clock, naive datetime).
    metadata : dict
        ``source``, ``layout`` (``"csv"`` or ``"labview"``), ``n_frames``, and with
        ``frames`` for a LabVIEW file ``unmatched`` (times beyond the last frame, left out).

    Raises
    ------
    InputFileError
        Empty files, unreadable lines, missing columns, times that go back or repeat,
        a frame listed twice: the file, the line and the cause.
    """
    df, meta = parse_frame_times(path)
    if frames is None:
        return df, meta
    names = [p.name for p in scan_folder(frames)]
    listed = df["frame"].astype(str)
    if _given_by_number(
        df["frame"], names
    ):  # frame k: the file numbered k (frame_numbers: Cam_00012.png, f7.png)
        number = listed.astype(int)
        named = dict(zip(frame_numbers(names, number), names, strict=True))
        known = number.isin(list(named))
        meta["unmatched"] = int((~known).sum())
        df = df[known.to_numpy()].reset_index(drop=True)
        df["frame"] = [named[k] for k in number[known]]
        meta["n_frames"] = len(df)
        meta["numbered"] = True
    return df, meta


def frame_table(
    frames: str | os.PathLike,
    frame_times: Source | None = None,
    pattern: str | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Which file is each frame of a sample, and its time: the one resolution that
    ``analyze`` and ``check`` share.

    Parameters
    ----------
    frames : path-like
        The frames: a folder, a video or a multi-page TIFF stack (:mod:`stretchcap.io.video`).
    frame_times : path-like, optional
        The frame-time file (:func:`read_frame_times`, given ``frames``: a frame given by
        number is the file that carries that number, :func:`frame_numbers`). Without it
        the times are read
        from the file names (:func:`frame_times_from_names`), a video's from its container
        (frame index over frame rate).
    pattern : str, optional
        With no frame-time file, the regular expression whose group ``t`` is the time [s]
        in a file name (default :data:`stretchcap.paper.FRAME_TIME_PATTERN`).

    Returns
    -------
    data : pandas.DataFrame
        ``frame`` (the frame's name in ``frames``: ``frames / name`` is what
        :func:`read_image` decodes), ``time_s``.
    metadata : dict
        The frame-time reader's, or ``layout = "names"`` and ``pattern``.
    """
    if frame_times is not None:
        return read_frame_times(frame_times, frames=frames)
    if is_video(frames) and not is_stack(frames):  # the container's times, as read_frames
        table = read_frames(frames).table()
        return table, {"source": str(frames), "layout": "container", "n_frames": len(table)}
    return frame_times_from_names(frames, pattern)


def frame_times_from_names(
    frames: str | os.PathLike | Sequence[str | os.PathLike], pattern: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    r"""Frame times [s] read from the frames' file names (``frame_0003_12.5s.png`` → 12.5).

    Parameters
    ----------
    frames : path-like or sequence of path-like
        A frames folder (its frames in natural order) or the frame files.
    pattern : str, optional
        A regular expression with a group named ``t``: the time in seconds, searched in
        each name's stem, the last match taken. Default
        :data:`stretchcap.paper.FRAME_TIME_PATTERN`, ``(?P<t>\d+(\.\d+)?)s``.

    Returns
    -------
    data : pandas.DataFrame
        ``frame`` (file name), ``time_s``.
    metadata : dict
        ``source``, ``layout`` (``"names"``), ``pattern``, ``n_frames``.

    Raises
    ------
    StretchcapError
        A pattern that is not a regular expression with a group ``t``.
    InputFileError
        A name the pattern does not match (the first named), times that go back or repeat.
    """
    import pandas as pd

    from stretchcap import paper

    pattern = paper.FRAME_TIME_PATTERN if pattern is None else pattern
    try:
        regex = re.compile(pattern)
    except re.error as exc:
        raise StretchcapError(
            f"frame_time_pattern {quote(pattern)}: not a regular expression ({exc})"
        ) from None
    if "t" not in regex.groupindex:
        raise StretchcapError(
            f"frame_time_pattern {quote(pattern)}: needs a group named t, the time in seconds "
            "(as in (?P<t>\\d+(\\.\\d+)?)s)"
        )
    if isinstance(frames, str | os.PathLike):
        paths, source = scan_folder(frames), str(frames)
    else:
        paths = [Path(p) for p in frames]
        source = str(paths[0].parent) if paths else "<frames>"
    times = []
    for p in paths:
        found = [m for m in regex.finditer(p.stem) if m.group("t") is not None]
        value = _float(found[-1].group("t")) if found else None
        if value is None:
            raise InputFileError(
                source,
                f"frame {p.name!r}: no time in its name by the pattern {quote(pattern)} "
                "(give the frames a frame-time file, or set frame_time_pattern)",
            )
        times.append(value)
    check_times(np.asarray(times, dtype=float), source, 0, rows=list(range(1, len(times) + 1)))
    data = pd.DataFrame({"frame": [p.name for p in paths], "time_s": times})
    meta = {"source": source, "layout": "names", "pattern": pattern, "n_frames": len(data)}
    return data, meta


def _plain_file_name(frame: str) -> bool:
    """A single path component that stays in its folder (not ``..``, no separator)."""
    return (
        bool(frame.strip())
        and frame not in (".", "..")
        and not any(sep in frame for sep in ("/", "\\", "\0"))
        and not re.match(r"^[A-Za-z]:", frame)
    )


def parse_frame_times(source: Source) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse a frame-time file from a path, open file or text. See :func:`read_frame_times`."""
    data, name = read_bytes(source)
    text, _ = decode(data, name)
    lines = text.splitlines()
    numbered = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip()]
    if not numbered:
        raise InputFileError(name, "empty file")
    if _LABVIEW.match(numbered[0][1]):
        df, layout = _labview(numbered, name), "labview"
    else:
        df, layout = _csv_times(numbered, name), "csv"
    rows = [n for n, _ in numbered[(0 if layout == "labview" else 1) :]]
    check_times(df["time_s"].to_numpy(), name, 0, rows=rows)
    for i, frame in enumerate(df["frame"].astype(str)):
        if not _plain_file_name(frame):
            raise InputFileError(
                name,
                f"frame {quote(frame)}: a frame is a file name in the frames folder "
                "(no folder, no '..', no absolute path)",
                rows[i],
            )
    dup = df["frame"].duplicated().to_numpy()
    if dup.any():
        i = int(np.flatnonzero(dup)[0])
        raise InputFileError(name, f"frame {df['frame'].iloc[i]!r} listed twice", rows[i])
    return df, {"source": name, "layout": layout, "n_frames": len(df)}


def _labview(numbered: list[tuple[int, str]], name: str) -> pd.DataFrame:
    import pandas as pd

    frames, stamps, times = [], [], []
    for lineno, line in numbered:
        m = _LABVIEW.match(line)
        elapsed = _float(m.group(3)) if m else None
        if m is None or elapsed is None:
            raise InputFileError(
                name, "expected number<TAB>YYYYMMDD-HHMMSS.mmm<TAB>elapsed seconds", lineno
            )
        frames.append(int(m.group(1)))
        stamps.append(m.group(2))
        times.append(elapsed)
    timestamp = pd.to_datetime(pd.Series(stamps), format="%Y%m%d-%H%M%S.%f", errors="coerce")
    if timestamp.isna().any():
        i = int(np.flatnonzero(timestamp.isna().to_numpy())[0])
        raise InputFileError(name, f"bad time stamp {stamps[i]!r}", numbered[i][0])
    return pd.DataFrame({"frame": frames, "time_s": times, "timestamp": timestamp})


_FRAME_NAMES = ("frame", "file", "filename", "file_name", "image", "name", "frame_file")
_TIME_NAMES = {"time_s": 1.0, "t": 1.0, "time": 1.0, "t_s": 1.0, "seconds": 1.0,
               "time [s]": 1.0, "time (s)": 1.0, "elapsed_s": 1.0, "time_ms": 1e-3,
               "t_ms": 1e-3, "time [ms]": 1e-3, "time (ms)": 1e-3}  # fmt: skip
"""The header variants of a frame-time CSV: the frame's column, and the time's with its
factor to seconds."""


def _csv_times(numbered: list[tuple[int, str]], name: str) -> pd.DataFrame:
    import pandas as pd

    first = numbered[0][1]
    sep = next((c for c in (",", ";", "\t") if c in first), ",")
    header = [c.strip().strip('"').strip().lower() for c in first.split(sep)]
    if len(header) < 2 or header[0] not in _FRAME_NAMES or header[1] not in _TIME_NAMES:
        raise InputFileError(
            name,
            f"expected a header frame,time_s (or a LabVIEW TAB file), got {header}: the "
            f"frame's column may be named {', '.join(_FRAME_NAMES)} and the time's "
            f"{', '.join(_TIME_NAMES)}",
            numbered[0][0],
        )
    factor = _TIME_NAMES[header[1]]
    frames, times = [], []
    for lineno, line in numbered[1:]:
        cells = [c.strip().strip('"') for c in line.split(sep)]
        t = _float(cells[1]) if len(cells) >= 2 else None
        if t is None or not cells[0].strip():
            raise InputFileError(
                name, f"expected {header[0]}{sep}{header[1]} (a name and a number)", lineno
            )
        frames.append(cells[0].strip())
        times.append(t * factor)
    if not frames:
        raise InputFileError(name, "no frame times", numbered[0][0])
    return pd.DataFrame({"frame": frames, "time_s": times})


def _float(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if np.isfinite(value) else None
