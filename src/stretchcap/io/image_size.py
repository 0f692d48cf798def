"""The size an image file declares in its header, read without decoding it: the one check of
the pixel limit (a decompression bomb) that ``check`` and ``analyze`` both apply to every
frame a frame-time file lists, so that the two refuse the same sample with the same reason.

Not public API. Pillow reads only the header on open. Every format a frames folder holds
(PNG, TIFF, JPEG, BMP) is one Pillow identifies, so the check comes before any decoder, and
OpenCV's own limit (``OPENCV_IO_MAX_IMAGE_PIXELS``, 2³⁰ by default) is never the one reached.
"""

from __future__ import annotations

import os
import warnings

from stretchcap import paper
from stretchcap._files import open_regular
from stretchcap.errors import InputFileError

__all__ = ["declared_header", "declared_size", "refuse_oversized"]

_MODES = {"1": "1-bit grey", "L": "8-bit grey", "LA": "8-bit grey + alpha", "P": "palette",
          "PA": "palette + alpha", "I": "32-bit grey", "F": "32-bit float grey",
          "RGB": "8-bit RGB", "RGBA": "8-bit RGBA", "CMYK": "CMYK", "YCbCr": "YCbCr",
          "LAB": "Lab", "HSV": "HSV"}  # fmt: skip
"""Pillow's image modes, as ``check`` names them (16-bit grey and 16-bit colour are told by
the raw mode of the header: ``I;16``, ``RGB;16B``)."""


def declared_header(path: str | os.PathLike) -> tuple[int, int, str] | None:
    """(width, height) [px] and the pixel mode the header of ``path`` declares (``8-bit
    grey``, ``16-bit grey``, ``8-bit RGB``, ``16-bit RGB``, ``palette``, ...); None for a file
    Pillow does not identify as an image (a decoder names what is wrong with it). Over
    twice :data:`stretchcap.paper.MAX_IMAGE_PIXELS` Pillow gives no size: refused here
    (InputFileError), as :func:`refuse_oversized` refuses a smaller excess."""
    from PIL import Image, UnidentifiedImageError

    Image.MAX_IMAGE_PIXELS = paper.MAX_IMAGE_PIXELS  # Pillow's bomb check at our limit
    try:
        with open_regular(path) as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(fh) as im:
                return int(im.size[0]), int(im.size[1]), _mode(im)
    except Image.DecompressionBombError:
        raise InputFileError(path, _too_large(f"more than {2 * _mp():g} MP")) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        return None


def _mode(im: object) -> str:
    """The pixel mode of an opened (not decoded) Pillow image, in words."""
    mode = str(getattr(im, "mode", ""))
    tile = getattr(im, "tile", None) or []
    args = tile[0][3] if tile and len(tile[0]) > 3 else None
    raw = args if isinstance(args, str) else (args[0] if isinstance(args, tuple) and args else "")
    if mode.startswith("I;16") or (mode in ("L", "I") and ";16" in str(raw)):
        return "16-bit grey"
    if mode in ("RGB", "RGBA") and ";16" in str(raw):
        return f"16-bit {mode}"
    return _MODES.get(mode, mode or "unknown mode")


def declared_size(path: str | os.PathLike) -> tuple[int, int] | None:
    """(width, height) [px] the header of ``path`` declares (:func:`declared_header`)."""
    header = declared_header(path)
    return None if header is None else (header[0], header[1])


def refuse_oversized(path: str | os.PathLike) -> None:
    """Refuse (InputFileError, naming the file and the limit) an image whose header declares
    more than :data:`stretchcap.paper.MAX_IMAGE_PIXELS` pixels."""
    size = declared_size(path)
    if size is not None and size[0] * size[1] > paper.MAX_IMAGE_PIXELS:
        raise InputFileError(path, _too_large(f"{size[0]} × {size[1]} pixels"))


def _mp() -> float:
    return paper.MAX_IMAGE_PIXELS / 1e6


def _too_large(what: str) -> str:
    return (
        f"the image header declares {what}, over the limit of {_mp():g} MP "
        "(MAX_IMAGE_PIXELS; a decompression bomb?): not decoded"
    )
