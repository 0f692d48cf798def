"""Drawing helpers the report's figures share: styles, table selection, bands, files.

matplotlib is imported inside the functions that draw, so that a rerun whose figures all
come from the cache never imports it (issue 13).
"""

from __future__ import annotations

import io
import threading
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import (
    EMPIRICAL,
    ISOTROPIC,
    LAMINATE,
    STANDARD_NU,
    THICKNESS_EXTRAPOLATED,
    TRANSITION_CORRECTED,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

PNG_DPI = paper.REPORT_PNG_DPI  # every PNG of the report and figures/ [dpi]
QC_DPI = 100  # the per-sample QC figures [dpi]: 560 px wide, as a sample's page shows them
QC_LABEL = "stretchcap-qc"  # the label of a per-sample QC figure (:func:`qc_figure`)
QC_TICKS = 4  # at most this many intervals between a QC axis' ticks (each tick costs text)
INCOMPRESSIBLE_NU = 0.5  # ν = 0.5, the incompressibility line of Figures 1d and 1e

FIGURE_2A_MODELS = (
    ISOTROPIC,
    "linear-elastic",
    "hyperelastic",
    "hyperelastic-incompressible",
    EMPIRICAL,
)
EMPIRICAL_MODELS = (EMPIRICAL, "empirical-incompressible")

# fixed colours so that a model looks the same in every figure (matplotlib's tab10)
_COLORS = {
    ISOTROPIC: "tab:red",
    "linear-elastic": "tab:orange",
    "hyperelastic": "tab:purple",
    "hyperelastic-incompressible": "tab:brown",
    EMPIRICAL: "tab:green",
    "empirical-incompressible": "tab:olive",
    STANDARD_NU: "tab:green",
    TRANSITION_CORRECTED: "tab:pink",
    THICKNESS_EXTRAPOLATED: "tab:cyan",
    LAMINATE: "tab:gray",
}
_MEASURED_COLOR = "tab:blue"
_BAND_ALPHA = 0.2
_PANEL = (6.4, 4.6)  # inches of a one-panel figure
_SUPTITLE_SIZE = 11  # [pt]
_TITLE_WIDTH = 0.94  # the share of the figure's width a title line may take (a margin each side)

_NU = {"w": r"$\nu_\mathrm{w}$", "t": r"$\nu_\mathrm{t}$"}
_STRAIN_LABEL = r"strain $\varepsilon_\mathrm{L}$ [%]"
_C_LABEL = "capacitance C [pF]"


# ---------------------------------------------------------------------------------------------
# small helpers


def _campaign(results: Mapping[str, Any]) -> str:
    return str(results.get("campaign") or "(unnamed)")


def _new_figure(paper_figure: str, campaign: str, ncols: int = 1, residual: bool = False) -> Figure:
    """A figure titled after the paper's figure, ``ncols`` panels (and, with ``residual``, a
    residual panel under each, a third of its height, sharing its strain axis)."""
    from matplotlib.figure import Figure

    height = _PANEL[1] * (1.35 if residual else 1)
    fig = Figure(figsize=(_PANEL[0] * (0.75 if ncols > 1 else 1) * ncols, height))
    fig.set_layout_engine("constrained")
    title = f"Recreates Figure {paper_figure} of the paper for campaign {campaign}"
    fig.suptitle(fit_title(title, fig.get_figwidth(), _SUPTITLE_SIZE), fontsize=_SUPTITLE_SIZE)
    if residual:
        fig.subplots(2, ncols, squeeze=False, sharex="col", height_ratios=[3, 1])
    else:
        fig.subplots(1, ncols, squeeze=False)
    return fig


def fit_title(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken into lines at spaces so that each line, set at ``fontsize`` [pt],
    takes at most :data:`_TITLE_WIDTH` of a figure ``width_in`` wide [in] (a word longer
    than that stays whole on its own line), the lines about equally long: a centred title
    then lies inside the figure."""
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.font_manager import FontProperties

    renderer, font = RendererAgg(1, 1, 72), FontProperties(size=fontsize)  # 72 dpi: in pt

    def measure(line: str) -> float:
        return float(renderer.get_text_width_height_descent(line, font, ismath=False)[0])

    # each word measured once, a line as its words and spaces (the text engine's widths)
    words = text.split()
    width = {w: measure(w) for w in words}
    space = measure("a a") - 2 * measure("a")

    def wrap(limit: float) -> list[list[str]]:
        lines: list[list[str]] = []
        used = 0.0
        for word in words:
            if lines and used + space + width[word] <= limit:
                lines[-1].append(word)
                used += space + width[word]
            else:
                lines.append([word])
                used = width[word]
        return lines

    def widest(lines: list[list[str]]) -> float:
        return max(sum(width[w] for w in line) + space * (len(line) - 1) for line in lines)

    lines = wrap(_TITLE_WIDTH * width_in * 72.0)  # [pt]
    if len(lines) > 1:  # balanced: the narrowest limit that needs no more lines
        low, high = widest(lines) / 2, widest(lines)
        while high - low > 0.5 * fontsize:
            mid = (low + high) / 2
            low, high = (mid, high) if len(wrap(mid)) > len(lines) else (low, mid)
        lines = wrap(high)
    return "\n".join(" ".join(line) for line in lines)


def drop_titles(fig: Figure) -> Figure:
    """``fig`` without its suptitle and its axes' titles (for a paper, where the caption
    says it): the texts emptied and left out of the layout; the figure returned."""
    if fig.get_suptitle():
        fig.suptitle("").set_in_layout(False)
    for ax in fig.axes:
        for loc in ("left", "center", "right"):
            if ax.get_title(loc=loc):
                ax.set_title("", loc=loc)
    return fig


def _target(
    ax: Axes | Iterable[Axes] | None,
    paper_figure: str,
    campaign: str,
    ncols: int = 1,
    residual: bool = False,
) -> tuple[Figure, list[Axes]]:
    """The figure and axes to draw on: the caller's ``ax`` (one or a sequence; its figure is
    returned, so that a user can restyle or combine), else a new figure of its own."""
    if ax is not None:
        from matplotlib.axes import Axes

        axes: list[Axes] = [ax] if isinstance(ax, Axes) else list(ax)
        return axes[0].get_figure(root=True), axes  # type: ignore[return-value]
    fig = _new_figure(paper_figure, campaign, ncols, residual)
    return fig, list(fig.axes)


def _rows(table: pd.DataFrame | None, **match: Any) -> pd.DataFrame:
    """Rows of ``table`` whose columns equal ``match`` (empty when the table or a column lacks)."""
    if table is None or table.empty or not set(match) <= set(table.columns):
        return pd.DataFrame()
    keep = np.ones(len(table), bool)
    for col, value in match.items():
        keep &= (table[col] == value).to_numpy()
    return table[keep].sort_values("strain") if "strain" in table.columns else table[keep]


def _pct(strain: Any) -> np.ndarray:
    return 100.0 * np.asarray(strain, float)


def _say_missing(ax: Axes, what: str) -> None:
    ax.text(0.5, 0.5, f"{what}\nnot in this campaign", transform=ax.transAxes, ha="center",
            va="center", fontsize=10, color="0.3")  # fmt: skip
    ax.set_xticks([])
    ax.set_yticks([])


def _note_missing(ax: Axes, names: Iterable[str]) -> None:
    names = list(names)
    if names:
        ax.text(0.98, 0.02, "not in this campaign: " + ", ".join(names), transform=ax.transAxes,
                ha="right", va="bottom", fontsize=7, color="0.4")  # fmt: skip


def _band(ax: Axes, x: Any, lower: Any, upper: Any, color: str, label: str | None) -> None:
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    if ok.any():
        ax.fill_between(_pct(np.asarray(x, float)[ok]), lo[ok], hi[ok], color=color,
                        alpha=_BAND_ALPHA, linewidth=0, label=label)  # fmt: skip


def _incompressibility_line(ax: Axes) -> None:
    ax.axhline(INCOMPRESSIBLE_NU, color="black", linestyle=":", linewidth=1.2,
               label=r"incompressible, $\nu$ = 0.5")  # fmt: skip


def qc_figure(size: tuple[float, float]) -> Figure:
    """A per-sample QC figure, ``size`` inches at :data:`QC_DPI`, labelled :data:`QC_LABEL`
    so that :func:`png_bytes` writes it cheaply: it is drawn for every sample (issue 27
    item 8: a sample's page shows it about 560 px wide, which 200 dpi drew four times
    over)."""
    from matplotlib.figure import Figure

    return Figure(figsize=size, dpi=QC_DPI, label=QC_LABEL)


def light_axes(ax: Axes) -> None:
    """Few ticks on ``ax`` (:data:`QC_TICKS`): a QC figure's ticks take most of its time."""
    ax.locator_params(nbins=QC_TICKS)


_QC_AXES = threading.local()  # per thread: (kind, panels) → the axes of a QC figure reused


def qc_axes(
    kind: str, size: tuple[float, float], margins: Mapping[str, float], panels: int = 1,
    ticks: bool = True,
) -> list[Axes]:  # fmt: skip
    """The ``panels`` axes of this thread's QC figure ``kind`` (:func:`qc_figure` of ``size``
    inches, ``margins`` for ``subplots_adjust``; with ``ticks`` few of them,
    :func:`light_axes`), made once and reused by every sample drawn in this thread, each
    time emptied of what the last one drew (:func:`clear_drawn`).

    A new figure with its axes and their ticks took about half of a QC figure's time; what
    a sample's figure shows does not depend on the samples drawn before it (the tests draw
    one after another and compare with a new figure). The figure is valid until the next
    call for the same kind in this thread: encode it first (:func:`png_bytes`).
    """
    slots = getattr(_QC_AXES, "slots", None)
    if slots is None:
        slots = _QC_AXES.slots = {}
    axes: list[Axes] | None = slots.get((kind, panels))
    if axes is None:
        fig = qc_figure(size)
        fig.subplots_adjust(**margins)
        axes = slots[(kind, panels)] = list(fig.subplots(1, panels, squeeze=False)[0])
        for ax in axes:
            if ticks:
                light_axes(ax)
    else:
        used = axes[0].get_figure(root=True)
        assert used is not None
        for image in list(used.images):  # a frame placed as pixels (figimage)
            image.remove()
        for ax in used.axes:  # a twin too
            clear_drawn(ax)
    return axes


def clear_drawn(ax: Axes) -> None:
    """``ax`` emptied of what was drawn on it (lines, collections, images, patches, texts,
    containers, its legend, titles and axis labels, their colours) and scaling to its next
    data again, its ticks and their settings kept (what :meth:`Axes.cla` would make anew)."""
    from matplotlib import rcParams

    for group in (ax.lines, ax.collections, ax.images, ax.patches, ax.texts, ax.artists):
        for artist in list(group):
            artist.remove()
    ax.containers.clear()
    if (legend := ax.get_legend()) is not None:
        legend.remove()
    for loc in ("left", "center", "right"):
        ax.set_title("", loc=loc)
    for label in (ax.xaxis.label, ax.yaxis.label):
        label.set_text("")
        label.set_color(rcParams["axes.labelcolor"])
    ax.set_prop_cycle(None)
    ax.relim()
    ax.autoscale()


_QC_CANVASES = threading.local()  # per thread: pixel size → the Agg canvas reused (png_bytes)


def _qc_canvas(fig: Figure) -> Any:
    """An Agg canvas for QC figure ``fig``, reused by every QC figure of its pixel size in
    this thread: its renderer, and the renderer's cache of parsed mathtext labels, are then
    made once per worker instead of once per figure (the parse took a third of the time)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvases = getattr(_QC_CANVASES, "by_size", None)
    if canvases is None:
        canvases = _QC_CANVASES.by_size = {}
    size = (*np.round(fig.get_size_inches() * fig.dpi).astype(int).tolist(), fig.dpi)
    canvas = canvases.get(size)
    if canvas is None:
        canvas = canvases[size] = FigureCanvasAgg(fig)
    else:  # the figure drawn on it is this one now; the renderer is cleared at each draw
        canvas.figure = fig
        fig.set_canvas(canvas)
    return canvas


def png_bytes(fig: Figure) -> bytes:
    """``fig`` as PNG: at :data:`PNG_DPI` (zlib level 6), or a QC figure (:func:`qc_figure`)
    at its :data:`QC_DPI` drawn on a reused Agg canvas (:func:`_qc_canvas`) and written as
    RGB at zlib level 1 (a larger file for a third of the encoding time)."""
    buf = io.BytesIO()
    if fig.get_label() != QC_LABEL:
        fig.savefig(buf, format="png", dpi=PNG_DPI)
        return buf.getvalue()
    from PIL import Image

    canvas = _qc_canvas(fig)
    canvas.draw()
    rgb = np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
    Image.fromarray(rgb).save(buf, format="png", compress_level=1)
    return buf.getvalue()


def save_svg(fig: Figure, path: Path) -> None:
    """``fig`` as SVG with its text kept as text (``svg.fonttype: none``), searchable and
    editable, at the layout already computed (no second layout pass)."""
    from matplotlib import rc_context

    fig.set_layout_engine("none")  # keep the layout the PNG computed: half the time
    with rc_context({"svg.fonttype": "none"}):
        fig.savefig(path, format="svg")


def _png_bytes(figure: Figure | Path | str | tuple[Any, ...]) -> bytes:
    """PNG bytes of a Figure, or of the PNG file (or the (PNG, SVG) pair) of one."""
    if hasattr(figure, "savefig"):  # a matplotlib Figure (not imported for a path)
        return png_bytes(figure)  # type: ignore[arg-type]
    path = Path(figure[0] if isinstance(figure, tuple) else figure)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise StretchcapError(f"figure {path}: cannot read it ({exc.strerror})") from None
