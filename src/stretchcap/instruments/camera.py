"""Cameras: OpenCV ``VideoCapture`` for USB/UVC cameras; GenICam cameras through harvesters.

:class:`OpenCVCamera` is the default (``--camera 0`` or a device path / stream URL); frames
are converted to grey, 16-bit kept when the camera delivers it. :class:`HarvestersCamera`
drives a GenICam machine-vision camera (the paper's Point Grey Grasshopper 3 class) through
a GenTL producer (``.cti``) with ``harvesters`` (an optional extra): **untested on hardware**;
no GenICam camera or producer can be reached here.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Clock, Frame

__all__ = ["OpenCVCamera", "HarvestersCamera", "to_grey"]


def to_grey(image: np.ndarray) -> np.ndarray:
    """A frame as one grey channel (8 or 16 bit kept)."""
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if image.ndim == 3 and image.shape[2] == 1:
        return image[:, :, 0]
    return image


class OpenCVCamera:
    """A camera OpenCV opens (``cv2.VideoCapture``).

    Parameters
    ----------
    spec : int or str
        Device index (``0``), device path or stream URL.
    clock : Clock
        The acquisition's clock; the time stamp is taken when the frame is read.
    capture : object, optional
        An opened ``cv2.VideoCapture``-like object (tests).

    Raises
    ------
    StretchcapError
        A camera that does not open.
    """

    def __init__(self, spec: int | str, clock: Clock, capture: Any = None) -> None:
        self.name = f"camera {spec}"
        self.clock = clock
        self._cap = cv2.VideoCapture(spec) if capture is None else capture
        if not self._cap.isOpened():
            raise StretchcapError(f"{self.name}: does not open")

    def grab(self) -> Frame:
        """One frame; refuses when the camera returns none."""
        ok, image = self._cap.read()
        t = self.clock.now()
        if not ok or image is None:
            raise StretchcapError(f"{self.name}: returned no frame")
        return Frame(t, to_grey(np.asarray(image)))

    def close(self) -> None:
        """Release the capture."""
        self._cap.release()


class HarvestersCamera:  # pragma: no cover - untested on hardware (no GenICam camera here)
    """A GenICam camera through a GenTL producer with ``harvesters``; untested on hardware.

    Parameters
    ----------
    cti : str
        Path of the GenTL producer (``.cti``) of the camera's vendor.
    clock : Clock
        The acquisition's clock.
    index : int
        Which of the producer's devices.
    """

    def __init__(self, cti: str, clock: Clock, index: int = 0) -> None:
        try:
            from harvesters.core import Harvester
        except ImportError:
            raise StretchcapError(
                "GenICam camera: harvesters is not installed (pip install harvesters)"
            ) from None
        self.name = f"GenICam camera {index} ({cti})"
        self.clock = clock
        self._h = Harvester()
        self._h.add_file(cti)
        self._h.update()
        if index >= len(self._h.device_info_list):
            raise StretchcapError(f"{self.name}: no such device")
        self._ia = self._h.create(index)
        self._ia.start()

    def grab(self) -> Frame:
        """One frame from the stream (a copy: the buffer goes back to the producer)."""
        with self._ia.fetch(timeout=2.0) as buffer:
            t = self.clock.now()
            c = buffer.payload.components[0]
            image = np.array(c.data.reshape(c.height, c.width), copy=True)
        if image.size == 0:
            raise StretchcapError(f"{self.name}: returned no frame")
        return Frame(t, image)

    def close(self) -> None:
        """Stop the stream and release the producer."""
        self._ia.stop()
        self._ia.destroy()
        self._h.reset()
