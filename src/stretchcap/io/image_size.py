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

__all__ = ["declared_size", "refuse_oversized"]


def declared_size(path: str | os.PathLike) -> tuple[int, int] | None:
    """(width, height) [px] the header of ``path`` declares; None for a file Pillow does not
    identify as an image (a decoder names what is wrong with it). Over twice
    :data:`stretchcap.paper.MAX_IMAGE_PIXELS` Pillow gives no size: refused here
    (InputFileError), as :func:`refuse_oversized` refuses a smaller excess."""
    from PIL import Image, UnidentifiedImageError

    Image.MAX_IMAGE_PIXELS = paper.MAX_IMAGE_PIXELS  # Pillow's bomb check at our limit
    try:
        with open_regular(path) as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(fh) as im:
                return int(im.size[0]), int(im.size[1])
    except Image.DecompressionBombError:
        raise InputFileError(path, _too_large(f"more than {2 * _mp():g} MP")) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        return None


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
