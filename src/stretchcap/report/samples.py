"""Per-sample figures of the report, so that a reviewer can audit each sample (issue 11).

Each function draws one check of one sample and returns its
:class:`matplotlib.figure.Figure`; given ``ax=`` (or ``fig=`` for the frames) it draws there
and returns that figure, so that a user can restyle them:

- :func:`figure_sync`: the clock-sync check, capacitance and extension on one time axis (the
  tensile clock, after the offset), titled with the offset ± its standard uncertainty;
- :func:`figure_frames`: the first, middle and last frame with the gauge's edges on every
  measured row and its measuring window (the region along the length);
- :func:`figure_rc`: the size of the series-RC correction against strain, C_s/C_p − 1 [%];
- :func:`figure_sample_nu`: the sample's own Hencky ν against its design's mean ± std.

The first three need the sample's raw records and frames, so they are drawn in the worker
that analyses the sample (:func:`draw_sample_figures`, from the pipeline's
:class:`~stretchcap.pipeline.results.SampleTrace`) and cached with it as PNG bytes; the
last needs the design's mean and is drawn with the report. matplotlib is imported inside.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap.pipeline.results import SampleTrace
from stretchcap.report._plot import (
    _NU,
    _STRAIN_LABEL,
    QC_LABEL,
    _pct,
    _rows,
    light_axes,
    png_bytes,
    qc_axes,
    qc_figure,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from stretchcap.imaging import GaugeResult

__all__ = [
    "WORKER_FIGURES",
    "draw_sample_figures",
    "figure_frames",
    "figure_rc",
    "figure_sample_nu",
    "figure_sync",
]

WORKER_FIGURES = ("sync", "frames", "rc")
"""The per-sample figures drawn in the worker, in the order of the report's section."""

_C_COLOR, _X_COLOR = "tab:blue", "tab:gray"
_SMALL = (5.6, 3.2)  # inches of a per-sample panel: 560 × 320 px at QC_DPI
_FRAME_PANEL = (2.4, 3.6)  # inches of one frame's panel


_MARGINS = {"left": 0.13, "right": 0.87, "bottom": 0.16, "top": 0.9}  # a fixed layout
_FRAME_MARGINS = {"left": 0.01, "right": 0.99, "bottom": 0.01, "top": 0.88, "wspace": 0.04}


def _figure(ax: Axes | None, size: tuple[float, float] = _SMALL) -> tuple[Figure, Axes]:
    """The caller's axes and their figure, or a new QC figure (:func:`qc_figure`) with a
    fixed layout (a constrained layout would take as long as the drawing, for every
    sample) and few ticks (:func:`light_axes`)."""
    if ax is not None:
        return ax.get_figure(root=True), ax  # type: ignore[return-value]
    fig = qc_figure(size)
    fig.subplots_adjust(**_MARGINS)
    ax = fig.add_subplot()
    light_axes(ax)
    return fig, ax


def _twin(ax: Axes) -> Axes:
    """A twin of ``ax`` with its own y axis on the right: the one made for it before when
    ``ax`` is a reused QC figure's (:func:`~stretchcap.report._plot.qc_axes`), else new."""
    fig = ax.get_figure(root=True)
    if fig is not None and fig.get_label() == QC_LABEL:
        for other in fig.axes:
            if other is not ax and other.get_shared_x_axes().joined(ax, other):
                return other
    right = ax.twinx()
    if fig is not None and fig.get_label() == QC_LABEL:
        light_axes(right)
    return right


def figure_sync(
    tensile_time_s: Any,
    extension_m: Any,
    lcr_time_s: Any,
    capacitance_f: Any,
    offset_s: float,
    offset_std_s: float,
    sample: str = "",
    ax: Axes | None = None,
) -> Figure:
    """Clock-sync check: extension [mm] and capacitance [pF] against the tensile clock [s].

    Parameters
    ----------
    tensile_time_s, extension_m : array-like
        The tensile record [s], [m].
    lcr_time_s, capacitance_f : array-like
        The LCR readings on the tensile clock (after the offset) [s] and Cp [F].
    offset_s, offset_std_s : float
        The clock offset and its standard uncertainty [s], shown in the title.
    sample : str
        The sample's name for the title.
    ax : matplotlib.axes.Axes, optional
        Draw here (the capacitance gets a twin axis); its figure is returned.
    """
    fig, ax = _figure(ax)
    ax.plot(tensile_time_s, 1e3 * np.asarray(extension_m, float), color=_X_COLOR,
            label="extension (tensile log)")  # fmt: skip
    ax.set_xlabel("time on the tensile clock [s]")
    ax.set_ylabel("extension [mm], tensile log", color=_X_COLOR)
    right = _twin(ax)
    right.plot(lcr_time_s, 1e12 * np.asarray(capacitance_f, float), color=_C_COLOR,
               linewidth=1, label="capacitance (LCR log, shifted)")  # fmt: skip
    right.set_ylabel("Cp [pF], LCR log shifted", color=_C_COLOR)  # the axes' colours: no legend
    ax.set_title(f"clock sync{' of ' + sample if sample else ''}: LCR offset "
                 f"{offset_s:.3f} ± {offset_std_s:.3f} s", fontsize=10, y=1.0)  # fmt: skip
    ax.grid(alpha=0.3)
    return fig


def figure_frames(
    images: Sequence[np.ndarray],
    gauges: Sequence[GaugeResult],
    labels: Sequence[str],
    fig: Figure | None = None,
    axes: Sequence[Axes] | None = None,
) -> Figure:
    """Frames with the gauge's detected edges (red, every measured row) and its measuring
    window (the region along the length, dashed yellow), one panel per frame.

    Parameters
    ----------
    images : sequence of ndarray
        Gray frames as the gauge read them (the length running vertically).
    gauges : sequence of GaugeResult
        The gauge's reading of each frame (``rows_px``, ``edges_px``, ``region_px``).
    labels : sequence of str
        Each panel's title (frame, strain, value).
    fig : matplotlib.figure.Figure, optional
        Draw into this figure (one subplot per frame is added); returned.
    axes : sequence of Axes, optional
        Draw on these, one per frame (``fig`` is then theirs).
    """
    if axes is not None:
        fig = axes[0].get_figure(root=True)
    else:
        if fig is None:
            fig = qc_figure((_FRAME_PANEL[0] * max(len(images), 1), _FRAME_PANEL[1]))
            fig.subplots_adjust(**_FRAME_MARGINS)
        axes = fig.subplots(1, max(len(images), 1), squeeze=False)[0]  # fixed layout: faster
    assert fig is not None
    for ax, image, gauge, label in zip(axes, images, gauges, labels, strict=False):
        _show_frame(ax, image)
        rows, edges = np.asarray(gauge.rows_px, float), np.asarray(gauge.edges_px, float)
        if rows.size and edges.size:
            for side in range(edges.shape[1]):
                ax.plot(edges[:, side], rows, color="red", linewidth=0.8,
                        label="detected edges" if side == 0 else None)  # fmt: skip
        for i, y in enumerate(gauge.region_px):
            if np.isfinite(y):
                ax.axhline(y, color="gold", linestyle="--", linewidth=1,
                           label="measuring window" if i == 0 else None)  # fmt: skip
        flags = ", ".join(gauge.flags)
        ax.set_title(label + (f"\nflags: {flags}" if flags else ""), fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    if len(images):
        axes[0].legend(fontsize=6, loc="upper left")
    return fig


def _show_frame(ax: Axes, image: np.ndarray) -> None:
    """Gray ``image`` on ``ax`` in its own pixel coordinates, its range stretched to black
    and white, sampled once onto the panel's pixels (block means where the frame is larger).

    On a QC figure (:func:`~stretchcap.report._plot.qc_figure`: a fixed layout, the panel's
    pixels known now) it is placed as those pixels (``figimage``) behind the axes, so that
    drawing neither resamples nor colour-maps it (which took most of the figure's time);
    elsewhere it is an ``imshow`` of the same pixels."""
    h, w = image.shape[:2]
    box = ax.bbox
    height, width = max(round(box.height), 1), max(round(box.width), 1)
    ky, kx = max(1, h // height), max(1, w // width)
    small = image[: h // ky * ky, : w // kx * kx].astype(float)
    if ky > 1 or kx > 1:
        small = small.reshape(h // ky, ky, w // kx, kx).mean(axis=(1, 3))
    # each panel pixel takes the block under its centre, in the frame's own pixels
    ri = np.minimum(((np.arange(height) + 0.5) * h / height) // ky, small.shape[0] - 1)
    ci = np.minimum(((np.arange(width) + 0.5) * w / width) // kx, small.shape[1] - 1)
    panel = small[np.ix_(ri.astype(int), ci.astype(int))]
    lo, hi = (float(np.nanmin(panel)), float(np.nanmax(panel))) if panel.size else (0.0, 1.0)
    gray = np.nan_to_num((panel - lo) * (255.0 / (hi - lo)) if hi > lo else panel * 0.0)
    rgba = np.full((height, width, 4), 255, np.uint8)
    rgba[..., :3] = np.clip(gray, 0, 255).astype(np.uint8)[:, :, None]
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    fig = ax.get_figure(root=True)
    if fig is not None and fig.get_label() == QC_LABEL:
        ax.patch.set_visible(False)  # the frame lies behind the axes
        fig.figimage(rgba, xo=round(box.x0), yo=round(box.y0), origin="upper", zorder=-1)
    else:
        ax.imshow(rgba, interpolation="nearest", aspect="auto",
                  extent=(-0.5, w - 0.5, h - 0.5, -0.5))  # fmt: skip


def figure_rc(strain: Any, cs_over_cp: Any, sample: str = "", ax: Axes | None = None) -> Figure:
    """The series-RC correction's size against strain: C_s/C_p − 1 [%] (0 where no D or Rp
    was logged or the correction is off)."""
    fig, ax = _figure(ax)
    ratio = np.asarray(cs_over_cp, float)
    ax.plot(_pct(strain), 100.0 * (ratio - 1.0), color="tab:purple", linewidth=1)
    ax.set_xlabel(_STRAIN_LABEL)
    ax.set_ylabel(r"$C_s/C_p - 1$ [%]")
    ax.set_title(f"series-RC correction{' of ' + sample if sample else ''}", fontsize=10, y=1.0)
    ax.grid(alpha=0.3)
    return fig


def figure_sample_nu(
    frames: pd.DataFrame,
    mean: pd.DataFrame | None,
    direction: str,
    sample: str = "",
    ax: Axes | None = None,
) -> Figure:
    """The sample's Hencky ν per frame (points; flagged frames left out; bars ± the gauge's
    u(ν) where the table has it) against its design's mean ± one standard deviation (line
    and band) over ``n`` samples.

    Parameters
    ----------
    frames : pandas.DataFrame
        The sample's rows of the poisson table (``strain``, ``nu_hencky``, ``flags``, and
        optionally ``nu_hencky_u``: random and systematic parts in quadrature).
    mean : pandas.DataFrame or None
        The design's rows of the mean ν table of this direction and definition "hencky".
    direction : {"w", "t"}
    """
    fig, ax = _figure(ax)
    if mean is not None and not mean.empty:
        m = mean.sort_values("strain")
        centre = pd.to_numeric(m["mean"], errors="coerce").to_numpy(float)
        std = pd.to_numeric(m["std"], errors="coerce").fillna(0.0).to_numpy(float)  # n = 1
        n = int(m["n"].max()) if "n" in m else 0
        x = _pct(m["strain"])
        ax.plot(x, centre, color="black", label=f"design mean (n = {n})")
        ax.fill_between(x, centre - std, centre + std, color="0.5", alpha=0.25, linewidth=0)
    ok = frames
    if "flags" in frames:
        ok = frames[frames["flags"].fillna("").astype(str).str.strip() == ""]
    ax.plot(_pct(ok["strain"]), ok["nu_hencky"], linestyle="none", marker="o", markersize=3,
            color="tab:blue", label=f"{sample or 'this sample'}, per frame")  # fmt: skip
    if "nu_hencky_u" in ok:  # the gauge's u(ν): random and systematic parts in quadrature
        ax.errorbar(_pct(ok["strain"]), ok["nu_hencky"], pd.to_numeric(ok["nu_hencky_u"]),
                    fmt="none", ecolor="tab:blue", elinewidth=0.8, label="± u(ν), gauge")  # fmt: skip
    ax.set_xlabel(_STRAIN_LABEL)
    ax.set_ylabel(f"Hencky {_NU.get(direction, 'ν')} [-]")
    ax.set_title(f"{sample}: Hencky {_NU.get(direction, 'ν')} against its design", fontsize=10,
                 y=1.0)  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def sample_nu_figure(
    sample: str, direction: str, poisson: pd.DataFrame | None, mean: pd.DataFrame | None
) -> Figure:
    """:func:`figure_sample_nu` of ``sample`` from the campaign's poisson and mean tables,
    drawn on this thread's reused QC figure: valid until the next one is drawn (the report
    writes its PNG at once)."""
    rows = _rows(poisson, sample=sample)
    design = str(rows["design"].iloc[0]) if not rows.empty else ""
    m = _rows(mean, design=design, direction=direction, definition="hencky")
    return figure_sample_nu(rows, m, direction, sample, ax=_reused("nu"))


def _reused(kind: str) -> Axes:
    """This thread's reused axes of a one-panel QC figure ``kind``
    (:func:`~stretchcap.report._plot.qc_axes`)."""
    return qc_axes(kind, _SMALL, _MARGINS)[0]


# ---------------------------------------------------------------------------------------------
# drawn in the worker


def _three(frames: Sequence[Any]) -> list[Any]:
    """The first, middle and last of ``frames`` (fewer when there are fewer)."""
    picks = sorted({0, (len(frames) - 1) // 2, len(frames) - 1}) if frames else []
    return [frames[i] for i in picks]


def _frames_figure(trace: SampleTrace) -> Figure:
    """Decode the first, middle and last frame only and gauge each again, as the analysis."""
    from stretchcap import imaging
    from stretchcap.imaging.sequence import width_in_window
    from stretchcap.io.frames import read_gray

    images, gauges, labels = [], [], []
    for path, strain in _three(trace.frames):
        image = read_gray(path)
        if image is None:
            continue
        if trace.view == "thickness":
            gauge = imaging.measure_thickness(image, trace.px_per_mm, trace.roi_mm)
        else:
            gauge = width_in_window(
                image, trace.px_per_mm, trace.roi_mm, centre_mm=trace.roi_centre_mm
            )
        images.append(image)
        gauges.append(gauge)
        labels.append(f"{Path(path).name}, {100 * strain:.0f} %: {gauge.value_mm:.3f} mm")
    axes = qc_axes("frames", (_FRAME_PANEL[0] * max(len(images), 1), _FRAME_PANEL[1]),
                   _FRAME_MARGINS, panels=max(len(images), 1), ticks=False)  # fmt: skip
    return figure_frames(images, gauges, labels, axes=axes)


def draw_sample_figures(trace: SampleTrace, sample: str) -> dict[str, bytes]:
    """The worker figures (:data:`WORKER_FIGURES`) the trace has data for, as PNG bytes,
    each drawn on this thread's reused QC figure of its kind."""
    out: dict[str, bytes] = {}
    if trace.tensile_time_s is not None and trace.lcr_time_s is not None:
        out["sync"] = png_bytes(figure_sync(trace.tensile_time_s, trace.extension_m,
                                            trace.lcr_time_s, trace.capacitance_f,
                                            trace.offset_s, trace.offset_std_s, sample,
                                            ax=_reused("sync")))  # fmt: skip
    if trace.frames and trace.view is not None:
        out["frames"] = png_bytes(_frames_figure(trace))
    if trace.rc_strain is not None and trace.cs_over_cp is not None:
        out["rc"] = png_bytes(figure_rc(trace.rc_strain, trace.cs_over_cp, sample,
                                        ax=_reused("rc")))  # fmt: skip
    return out


def flagged_frames(poisson: pd.DataFrame | None, sample: str) -> list[tuple[str, str, str]]:
    """The sample's flagged frames as (frame, strain text, why) from the poisson table, the
    flags spelled out by the gauge's :data:`~stretchcap.imaging.FLAGS`."""
    from stretchcap.imaging import FLAGS

    rows = _rows(poisson, sample=sample)
    if rows.empty or "flags" not in rows:
        return []
    out = []
    for _, r in rows.iterrows():
        keys = [k for k in str(r["flags"] if pd.notna(r["flags"]) else "").split(";") if k]
        if keys:
            why = "; ".join(f"{k}: {FLAGS.get(k, k)}" for k in keys)
            out.append((str(r["frame"]), f"{100 * float(r['strain']):.1f} %", why))
    return out
