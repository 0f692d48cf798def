"""The chunk structure of a PNG file, checked before a decoder sees it.

libpng, under OpenCV, prints ``libpng error: ...`` (or ``libpng warning: ...``) on stderr
for a damaged file, between our own lines, before OpenCV returns no image; it cannot be
told not to. So a PNG is walked first, chunk by chunk (PNG, ISO/IEC 15948, sections 5 and
11): each chunk's length within the file, its type and its CRC, an ``IHDR`` first and
valid, a ``PLTE`` before the image data of a palette image, the ``IDAT`` chunks
consecutive, enough of them for the size the header declares (deflate packs at most 1032
bytes into one), and an ``IEND``. A damaged file is named with what is wrong
(:func:`png_damage`) and is never handed to libpng. The walk reads the bytes already in
memory and inflates nothing (under 5 % of decoding the file: 4 % measured on a 2448 × 2048
frame): a deflate stream broken *inside* a chunk whose CRC was computed over the broken
bytes (a writer's bug) still reaches libpng.

A sound file is handed on with the chunks its pixels are made of only
(:func:`png_pixels`): libpng also checks the chunks OpenCV does not use (a colour profile,
text, gamma) and prints ``libpng warning: iCCP: too short`` and the like for an odd one.

Why not Pillow's ``verify()``: it checks the CRCs and the end of the file too, but names a
bad header "cannot identify image file", fails on a file without image data with an
IndexError, and cannot tell too little image data without decoding it; one walk does all
of these and says which.

Not public API.
"""

from __future__ import annotations

import struct
import zlib
from typing import Any

__all__ = ["PNG_SIGNATURE", "png_damage", "png_pixels"]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}
"""The bit depths each colour type allows (grey, RGB, palette, grey + alpha, RGBA)."""
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}
_MAX_DEFLATE_RATIO = 1032  # bytes out per byte in, at most (RFC 1951: a 258-byte match in 2 bits)
_PIXEL_CHUNKS = (b"IHDR", b"PLTE", b"tRNS", b"IDAT", b"IEND")
"""The chunks a PNG's pixels are made of, as OpenCV decodes them (tRNS: the alpha channel
of a palette, grey or RGB image)."""


def png_damage(data: Any) -> str | None:
    """What is wrong with the chunk structure of the PNG file ``data`` (any buffer: bytes,
    a NumPy array of uint8), in a few words; None for a sound one, and for data that is not
    a PNG (no PNG signature: left to the decoders)."""
    view = memoryview(data).cast("B")
    if bytes(view[:8]) != PNG_SIGNATURE:
        return None
    pos, size, idat, after_idat, palette = 8, len(view), 0, False, False
    header: tuple[int, int, int, int] | None = None
    while True:
        if pos + 12 > size:
            return "cut short (no IEND chunk)"
        (length,) = struct.unpack_from(">I", view, pos)
        kind = bytes(view[pos + 4 : pos + 8])
        name = kind.decode("latin-1")
        if not kind.isalpha() or not kind.isascii():
            return f"no chunk where one should start (byte {pos})"
        if pos + 12 + length > size:
            return (
                f"cut short in its {name} chunk ({length} bytes declared, {size - pos - 12} there)"
            )
        (crc,) = struct.unpack_from(">I", view, pos + 8 + length)
        if zlib.crc32(view[pos + 4 : pos + 8 + length]) != crc:
            return f"a bad CRC in its {name} chunk"
        body = view[pos + 8 : pos + 8 + length]
        if header is None:
            if kind != b"IHDR":
                return f"{name} where the IHDR chunk should be"
            found = _header(body)
            if isinstance(found, str):
                return found
            header = found
        elif kind == b"PLTE":
            palette = True
        elif kind == b"IDAT":
            if after_idat:
                return "its IDAT chunks apart (another chunk between them)"
            if header[2] == 3 and not palette:
                return "a palette image without a PLTE chunk before its image data"
            idat += length
        elif kind == b"IEND":
            break
        elif idat:
            after_idat = True
        pos += 12 + length
    if not idat or header is None:
        return "no image data (no IDAT chunk)"
    width, height, colour, depth = header
    row = (width * _CHANNELS[colour] * depth + 7) // 8
    if idat * _MAX_DEFLATE_RATIO < height * (row + 1):
        return f"{idat} bytes of image data, too few for {width} × {height} pixels"
    return None


def _header(body: memoryview) -> tuple[int, int, int, int] | str:
    """``(width, height, colour type, bit depth)`` of a sound IHDR chunk, else what is
    wrong with it."""
    if len(body) != 13:
        return f"an IHDR chunk of {len(body)} bytes (13 expected)"
    width, height, depth, colour, method, filtering, interlace = struct.unpack(">IIBBBBB", body)
    if not (0 < width < 2**31 and 0 < height < 2**31):
        return f"a header that declares {width} × {height} pixels"
    if depth not in _DEPTHS.get(colour, ()):
        return f"a header of colour type {colour} and bit depth {depth} (no such PNG)"
    if method or filtering or interlace > 1:
        return "a header of an unknown compression, filter or interlace method"
    return width, height, colour, depth


def png_pixels(data: Any) -> Any:
    """The sound PNG file ``data`` (:func:`png_damage` found nothing) with its
    :data:`_PIXEL_CHUNKS` only, as a NumPy array of uint8: OpenCV decodes the same pixels
    from it, and libpng has no other chunk to warn about. ``data`` itself when it is not a
    PNG or has no other chunk (nothing is copied)."""
    import numpy as np

    view = memoryview(data).cast("B")
    if bytes(view[:8]) != PNG_SIGNATURE:
        return data
    kept, pos, dropped = [view[:8]], 8, False
    while pos + 12 <= len(view):
        (length,) = struct.unpack_from(">I", view, pos)
        kind = bytes(view[pos + 4 : pos + 8])
        if kind in _PIXEL_CHUNKS:
            kept.append(view[pos : pos + 12 + length])
        else:
            dropped = True
        pos += 12 + length
        if kind == b"IEND":
            break
    return np.frombuffer(b"".join(kept), np.uint8) if dropped else data
