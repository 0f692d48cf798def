"""Thickness of the same material over a series of side-view frames (:class:`ThicknessTracker`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import cv2
import numpy as np

from stretchcap import paper
from stretchcap.imaging.gauge import (
    INFORMATIONAL_FLAGS,
    WINDOW_PX,
    GaugeResult,
    _check_scale,
    _failed,
    _orient,
    measure_thickness,
)
from stretchcap.io.frames import read_array

__all__ = ["ThicknessTracker"]


class ThicknessTracker:
    """Thickness of the same piece of material over a series of side-view frames.

    The paper found the thickness "by tracking the thickness change of a specified area over
    two subsequent images". The tracker does exactly that, and chains the changes:

    1. in each frame an anchor region (``roi_mm`` long, centred, or at ``centre_px``) is
       measured and its patch (the region's rows, the dielectric's columns with a margin of
       electrode) kept;
    2. in the next frame that patch, stretched along the length by the axial stretch between
       the two frames, is found again by normalised cross-correlation
       (``cv2.matchTemplate``, ``TM_CCOEFF_NORMED``, sub-pixel parabolic peak) and measured:
       the ratio of the two is the thickness stretch of that material between the frames;
    3. the reported thickness is the first anchor's thickness times the product of the
       ratios, so it follows one material's thickness even when the material moves through
       and out of the view (a fixed camera and a moving grip), and does not mix in the
       variation of thickness along the sample.

    A frame whose patch is not found, or whose measurement fails, is flagged and skipped; the
    next frame is tracked from the last good anchor. Without a stretch the ratio between
    frames is searched over ``scales``. The sample needs some texture or thickness variation
    along its length; where it has none (the FE lab's side views) the match is noise and
    lands anywhere, which costs only the light's bias between two places on each link (ν_t
    0.558 on the FE lab's thickness sample, 0.555 with a match that stayed with the light).

    Parameters
    ----------
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the anchor region [mm].
    axis : {"vertical", "horizontal"}
        Direction of the sample's length in the frame.
    centre_px : float, optional
        Centre of the anchor region along the length [px]; the frame's centre by default.
    scales : sequence of float
        Candidate stretch ratios between consecutive frames when no stretch is given [-].
    """

    def __init__(
        self,
        px_per_mm: float,
        roi_mm: float = 10.0,
        axis: str = "vertical",
        centre_px: float | None = None,
        scales: Sequence[float] = tuple(np.round(np.arange(0.96, 1.1001, 0.005), 4)),
    ) -> None:
        _check_scale(px_per_mm, roi_mm)
        _orient(np.empty((1, 1)), axis)
        self.px_per_mm, self.roi_mm, self.axis = px_per_mm, roi_mm, axis
        self.centre_px = centre_px
        self.scales = np.asarray(scales, dtype=float)
        self.region: tuple[float, float] | None = None
        self._patch: np.ndarray | None = None
        self._cols = (0, 0)
        self._stretch: float | None = None
        self._anchor_mm = float("nan")  # the anchor's thickness in its frame
        self._chain = float("nan")  # thickness of the first material, chained [mm]
        self._shift = 0.0  # how far the material moved along the length last time [px]

    def update(
        self,
        image: np.ndarray | None,
        axial_stretch: float | None = None,
        edge_levels: Sequence[float] = (),
    ) -> GaugeResult:
        """Measure the next frame.

        Parameters
        ----------
        image : ndarray or None
            Gray side-view frame (None: "unreadable"; the anchor is kept for the next one).
        axial_stretch : float, optional
            Axial stretch λ = 1 + ε of the sample at this frame, relative to any fixed
            reference (only ratios between frames are used) [-].
        edge_levels : sequence of float, optional
            Levels at which the tracked material is measured too
            (:attr:`~.gauge.GaugeResult.level_values_mm`, scaled as the value is).

        Returns
        -------
        GaugeResult
            Chained thickness [mm] of the first frame's material; ``region_px`` is where the
            tracked patch is in this frame. Its ``u_mm`` is the tracked measurement's
            random part scaled to the chain (the same relative uncertainty): each link
            ``tracked_k / anchor_(k-1)`` measures the same material in two frames, whose edge
            texture moves with it, so the links' errors largely cancel along the chain. On
            the virtual lab's thickness frames (``tests/test_pipeline_sample.py``), against
            the tracked material's own thickness, it gives RMS(error / u) of ν_t = 1.06 at
            four times the lab's pixel noise but 0.45 at the lab's own: there the rows'
            widths vary smoothly (the material's waves), their differences correlate, and
            ρ of :func:`~.gauge._uncertainty` is clipped at 0.95 (u too wide).
        """
        gray = None if image is None else read_array(image)
        if gray is None:
            return _failed(["unreadable"], self.region or (np.nan, np.nan))
        frame = _orient(gray, self.axis)
        if self._patch is None:
            anchor = self._anchor(gray, frame, axial_stretch, edge_levels)
            if np.isfinite(anchor.value_mm):
                self._chain = anchor.value_mm
            return anchor
        ratio = None
        if axial_stretch is not None and self._stretch is not None:
            ratio = float(axial_stretch) / self._stretch
        start, stop = self._locate(frame, ratio)
        lo, hi = max(start, 0.0), min(stop, float(frame.shape[0]))
        if hi - lo < 0.3 * (stop - start):
            return _failed(["track-lost"], (start, stop))
        tracked = measure_thickness(
            gray, self.px_per_mm, self.roi_mm, self.axis, region=(lo, hi), edge_levels=edge_levels
        )
        if not np.isfinite(tracked.value_mm) or set(tracked.flags) - INFORMATIONAL_FLAGS:
            return tracked if tracked.flags else _failed(["track-lost"], (start, stop))
        change = tracked.value_mm / self._anchor_mm
        assert self.region is not None  # set with the patch, by the first frame
        self._shift = 0.5 * (start + stop) - 0.5 * sum(self.region)
        anchor = self._anchor(gray, frame, axial_stretch)
        if not np.isfinite(anchor.value_mm):
            return anchor
        self._chain *= change
        scale = self._chain / tracked.value_mm
        return replace(
            tracked,
            value_mm=self._chain,
            std_mm=tracked.std_mm * scale,
            u_mm=tracked.u_mm * scale,
            level_values_mm=tuple(v * scale for v in tracked.level_values_mm),
        )

    def _anchor(
        self,
        gray: np.ndarray,
        frame: np.ndarray,
        axial_stretch: float | None,
        edge_levels: Sequence[float] = (),
    ) -> GaugeResult:
        """Measure the anchor region of this frame and keep its patch for the next one."""
        result = measure_thickness(
            gray,
            self.px_per_mm,
            self.roi_mm,
            self.axis,
            region=self._anchor_region(frame),
            edge_levels=edge_levels,
        )
        if not np.isfinite(result.value_mm):
            return result
        self.region = result.region_px
        self._anchor_mm = result.value_mm
        centre = np.nanmedian(result.centre_px)
        half = 0.5 * result.value_mm * self.px_per_mm + 2 * WINDOW_PX
        self._cols = (max(int(centre - half), 0), min(int(centre + half) + 1, frame.shape[1]))
        r0, r1 = (int(round(v)) for v in self.region)
        if self._cols[1] > self._cols[0] and r1 - r0 > 8:
            columns = frame[:, self._cols[0] : self._cols[1]].astype(np.float32)
            self._patch = _texture_only(columns)[max(r0, 0) : r1]
        self._stretch = None if axial_stretch is None else float(axial_stretch)
        return result

    def _anchor_region(self, frame: np.ndarray) -> tuple[float, float] | None:
        """The anchor: at ``centre_px`` or the frame's centre, moved against the material's
        last motion by half of it, so that the material stays in view in the next frame."""
        length = frame.shape[0]
        half = 0.5 * self.roi_mm * self.px_per_mm
        centre = 0.5 * (length - 1) if self.centre_px is None else float(self.centre_px)
        centre -= 0.5 * self._shift
        centre = min(max(centre, half), length - half)
        if self.centre_px is None and self._shift == 0.0:
            return None
        return (centre - half, centre + half)

    def _locate(self, frame: np.ndarray, ratio: float | None) -> tuple[float, float]:
        """Where the previous patch, stretched by ``ratio``, is in ``frame``: (start, stop)."""
        patch, region = self._patch, self.region
        assert patch is not None and region is not None  # set by the first frame
        c0, c1 = self._cols
        pad = 2 * WINDOW_PX
        lo, hi = max(c0 - pad, 0), min(c1 + pad, frame.shape[1])
        band = _texture_only(frame[:, lo:hi].astype(np.float32))
        best = (-np.inf, 0.0, 1.0)
        for q in [ratio] if ratio is not None else self.scales:
            h = int(round(patch.shape[0] * q))
            if h < 8 or h > band.shape[0] or patch.shape[1] > band.shape[1]:
                continue
            templ = cv2.resize(patch, (patch.shape[1], h), interpolation=cv2.INTER_LINEAR)
            score = cv2.matchTemplate(band, templ, cv2.TM_CCOEFF_NORMED)
            line = score[:, score.max(axis=0).argmax()]
            y = int(line.argmax())
            if line[y] > best[0]:
                best = (float(line[y]), y + _parabolic_peak(line, y), h / patch.shape[0])
        _, top, q = best
        r0, r1 = region
        start = top + (r0 - round(r0)) * q
        return (start, start + (r1 - r0) * q)


def _texture_only(image: np.ndarray) -> np.ndarray:
    """The image less its local mean along the length: per column, a Gaussian of σ =
    ``paper.TRACKER_TEXTURE_SIGMA_PX`` along the length (``cv2.GaussianBlur``, the ends
    mirrored).

    A side view is nearly the same on every row (two parallel edges); what tells one piece
    of material from another is its texture and its small thickness variation. Removing the
    local mean keeps the edges, the light (uneven, darker in the corners, and staying where
    it is while the material moves) and the slow thickness variation out of the match. The
    anchor's patch is cut from its frame filtered whole, as the frame it is searched in is,
    so that both have the same mean removed. With the column means of the whole frame
    removed from the frame and those of the patch's own rows from the patch (the tracker
    before issue 26), the two differed by the local light and thickness, and on the virtual
    lab a patch that moved 170 px matched the light at its old place instead (four links
    2.7 mm of material off, ν_t −0.038 on the whole pull).
    """
    sigma = paper.TRACKER_TEXTURE_SIGMA_PX
    return image - cv2.GaussianBlur(image, (1, 0), sigmaX=0.0, sigmaY=sigma)


def _parabolic_peak(values: np.ndarray, i: int) -> float:
    """Sub-sample offset of a peak at index ``i`` by a parabola through its neighbours."""
    if i <= 0 or i >= len(values) - 1:
        return 0.0
    a, b, c = values[i - 1], values[i], values[i + 1]
    den = a - 2.0 * b + c
    return float(0.5 * (a - c) / den) if den < 0 else 0.0
