"""Sub-pixel width and thickness gauges for test frames.

A frame shows a strip (the sensor seen from the front: its width; or from the side: the
white dielectric between two black electrodes, its thickness). Its length runs along
``axis`` ("vertical": along the image rows' index, as in a tensile tester). On every image
row of a region of interest (ROI) centred along the length, the two edges of the strip are
located to a fraction of a pixel by fitting a blurred step, Eq. (1), to the row's profile.
The row widths are corrected for the strip's tilt, Eq. (2), outlier rows are rejected and
the rest averaged.

.. math::

    I(x) = a + b\\,\\Phi\\!\\left(\\frac{x - x_0}{\\sigma}\\right) + c\\,(x - x_c)
    \\qquad (1)

    w = (x_r - x_l)\\cos\\theta, \\qquad \\tan\\theta = \\frac{d x_m}{d y}
    \\qquad (2)

with :math:`\\Phi` the standard normal CDF (an erf), :math:`x_0` the edge (the 50 % point
of the step), :math:`\\sigma` the blur, :math:`c` a linear background for uneven light,
:math:`x_m = (x_l + x_r)/2` the centre line and :math:`\\theta` its tilt. Method, bias and
noise are in ``docs/imaging.md``.

Functions never raise for a bad frame: they return a :class:`GaugeResult` whose ``flags``
say what is wrong (:data:`FLAGS`) and whose value is NaN where no measurement is possible.
Pixel sizes enter as ``px_per_mm`` and leave as mm, the field's units for frames.

Frames are decoded by :mod:`stretchcap.io.frames` (the one decoder and folder scan), which
also shapes the results as the table of ``stretchcap measure``; :func:`measure_frames`
reports its progress through a callback.

The package: :mod:`~stretchcap.imaging.gauge` (one frame: edges, width, thickness and their
uncertainty), :mod:`~stretchcap.imaging.tracker` (the same material over frames) and
:mod:`~stretchcap.imaging.sequence` (many frames, and the flags that need the sequence). Frames are read by
:mod:`stretchcap.io.frames`.

The names are imported when first used (:func:`__getattr__`), so that a gauging worker
imports the gauge alone (no pandas).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from stretchcap._lazy import attach

if TYPE_CHECKING:
    from stretchcap.imaging.gauge import (
        FLAGS,
        INFORMATIONAL_FLAGS,
        GaugeResult,
        edge_centroid,
        edge_erf,
        level_readings,
        measure_thickness,
        measure_width,
        serious,
        systematic_u,
    )
    from stretchcap.imaging.sequence import (
        GaugedFrames,
        ProgressCallback,
        gauge_frames,
        level_frames,
        measure_frames,
        systematic_readings,
    )
    from stretchcap.imaging.tracker import ThicknessTracker

__all__ = [
    "FLAGS",
    "INFORMATIONAL_FLAGS",
    "GaugeResult",
    "ThicknessTracker",
    "ProgressCallback",
    "edge_centroid",
    "edge_erf",
    "level_readings",
    "GaugedFrames",
    "gauge_frames",
    "level_frames",
    "measure_frames",
    "measure_thickness",
    "measure_width",
    "serious",
    "systematic_readings",
    "systematic_u",
]

_WHERE = {
    **dict.fromkeys(
        ["FLAGS", "INFORMATIONAL_FLAGS", "GaugeResult", "edge_centroid", "edge_erf",
         "level_readings", "measure_thickness", "measure_width", "serious", "systematic_u"],
        "stretchcap.imaging.gauge",
    ),
    **dict.fromkeys(
        ["GaugedFrames", "ProgressCallback", "gauge_frames", "level_frames", "measure_frames",
         "systematic_readings"],
        "stretchcap.imaging.sequence",
    ),
    "ThicknessTracker": "stretchcap.imaging.tracker",
}  # fmt: skip
__getattr__, __dir__ = attach(__name__, _WHERE, ("gauge", "sequence", "tracker"))
