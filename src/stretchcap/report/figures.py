"""The paper's Figures 1c-3b drawn for a campaign (:mod:`stretchcap.report`).

Each ``figure_*`` function draws one of the paper's figures from the analysis of a campaign,
typed (:class:`~stretchcap.report.data.FigureData`: from the analysis' result, or read from
its output folder; its tidy tables ``poisson.csv``, the mean ν table, ``capacitance.csv``
and ``models.csv`` as DataFrames, see ``docs/report.md``) and returns a
:class:`matplotlib.figure.Figure` built without pyplot, so no global state is touched; given
``ax=`` it draws on the caller's axes and returns their figure, so that a user can restyle
or combine the figures. Titles say which paper figure is recreated and for which campaign.

Units: the tables hold engineering strain as a fraction (1.5 = 150 %) and capacitance in
pF; the axes show strain in % and capacitance in pF. A design or curve that the campaign
lacks leaves its panel saying so instead of failing.

Reference: Rijkers et al., "Nonlinear Poisson's ratio for modeling hyperelastic capacitive
sensors" (the paper in ``shared/paper``), Figures 1-3.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.pipeline.results import (
    LAMINATE,
    MEASURED_FIT,
    STANDARD,
    STANDARD_NU,
    THICKNESS_EXTRAPOLATED,
    TRANSITION_CORRECTED,
)
from stretchcap.report._plot import (
    _C_LABEL,
    _COLORS,
    _MEASURED_COLOR,
    _NU,
    _STRAIN_LABEL,
    EMPIRICAL_MODELS,
    FIGURE_2A_MODELS,
    _band,
    _incompressibility_line,
    _note_missing,
    _pct,
    _rows,
    _say_missing,
    _target,
    drop_titles,
)
from stretchcap.report.data import TABLES, FigureData
from stretchcap.report.marks import point_marks

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "figure_1c",
    "figure_1d",
    "figure_1e",
    "figure_2a",
    "figure_2b",
    "figure_2cde",
    "figure_3a",
    "figure_3b",
    "FIGURES",
    "ReportFigure",
    "REPORT_FIGURES",
    "register_figure",
    "figures_for",
    "CAPTIONS",
    "make_figures",
    "sample_counts",
]

FIGURE_2CDE_DESIGNS = ("half-length", "half-width", "double-thickness")
FIGURE_3A_DESIGN = "quarter-length-half-width"
FIGURE_3B_DESIGN = "half-thickness"
_MIN_N = paper.REPORT_MIN_SAMPLES
_SIGMA = paper.REPORT_OUTLIER_SIGMA
_RESIDUAL_LIMIT = 25.0  # largest |model − fit| the residual panel shows [%]


# ---------------------------------------------------------------------------------------------
# Poisson's ratio figures (1c, 1d, 1e)


def _mean_curve(
    ax: Axes,
    poisson_mean: pd.DataFrame | None,
    design: str,
    direction: str,
    definition: str,
    color: str,
    label: str,
    band: bool = True,
    **style: Any,
) -> bool:
    """Draw mean ν (± std band); False when the table has no such rows."""
    m = _rows(poisson_mean, design=design, direction=direction, definition=definition)
    if m.empty:
        return False
    ax.plot(_pct(m["strain"]), m["mean"], color=color, label=label, **style)
    few = point_marks(m, None)["few"].to_numpy(bool)
    if few.any():
        ax.plot(_pct(m["strain"][few]), m["mean"][few], linestyle="none", marker="o",
                markerfacecolor="white", color=color, label=f"mean of < {_MIN_N} samples")  # fmt: skip
    if band:
        mean, std = m["mean"].to_numpy(float), m["std"].to_numpy(float)
        _band(ax, m["strain"], mean - std, mean + std, color, None)
    return True


def _frames(ax: Axes, poisson: pd.DataFrame | None, design: str, direction: str, column: str,
            color: str) -> None:  # fmt: skip
    """Every sample's per-frame ratios as faint points (frames with flags left out)."""
    f = _rows(poisson, design=design, direction=direction)
    if f.empty or column not in f.columns:
        return
    if "flags" in f.columns:
        f = f[f["flags"].fillna("").astype(str).str.strip() == ""]
    ax.plot(_pct(f["strain"]), f[column], linestyle="none", marker=".", markersize=3,
            color=color, alpha=0.35)  # fmt: skip


def _nu_axes(ax: Axes) -> None:
    ax.set_xlabel(_STRAIN_LABEL)
    ax.set_ylabel(r"Poisson's ratio $\nu$ [-]")
    ax.grid(alpha=0.3)


def _marked_points(ax: Axes, m: pd.DataFrame, marker: str, color: str, label: str) -> None:
    """Mean points: filled where sound, hollow where they rest on too few samples, a red
    cross where far from the design's fit (both marks where both hold)."""
    few, far = m["few"].to_numpy(bool), m["far"].to_numpy(bool)
    x, y = _pct(m["strain"]), m["mean"].to_numpy(float)
    ax.plot(x[~few & ~far], y[~few & ~far], linestyle="none", marker=marker, markersize=4,
            color=color, label=label)  # fmt: skip
    if few.any():
        ax.plot(x[few], y[few], linestyle="none", marker=marker, markersize=6, color=color,
                markerfacecolor="white", label=f"{label}: < {_MIN_N} samples")  # fmt: skip
    if far.any():
        ax.plot(x[far], y[far], linestyle="none", marker="x", markersize=8, color="red",
                label=f"{label}: > {_SIGMA:g} robust σ from its fit")  # fmt: skip


def figure_1c(data: FigureData, design: str = STANDARD, ax: Axes | None = None) -> Figure:
    """Figure 1c: the linear-elastic (Cauchy, Eq 2) and hyperelastic (Hencky, Eq 3) ν_w.

    The paper shows silicone alone; here the campaign's ``design`` (the standard sensor's
    dielectric) is shown, mean ± std over its width samples, with every frame as a point.
    Drawn on ``ax`` when given (its figure is returned); means of fewer than three samples
    are hollow markers.
    """
    fig, (ax,) = _target(ax, "1c", data.campaign)
    drawn = False
    for definition, color, name in (("cauchy", "tab:orange", "Cauchy (Eq 2)"),
                                    ("hencky", "tab:blue", "Hencky (Eq 3)")):  # fmt: skip
        _frames(ax, data.poisson, design, "w", f"nu_{definition}", color)
        drawn |= _mean_curve(ax, data.poisson_mean, design, "w", definition, color,
                             f"{name}, mean ± std")  # fmt: skip
    if not drawn:
        _say_missing(ax, f"width samples of design {design!r}")
        return fig
    ax.set_title(f"{_NU['w']} by definition, design {design} (paper: silicone)", fontsize=10)
    _nu_axes(ax)
    ax.legend(fontsize=8)
    return fig


def figure_1d(data: FigureData, design: str = STANDARD, ax: Axes | None = None) -> Figure:
    """Figure 1d: Hencky ν_w and ν_t of the standard design's dielectric, mean ± std.

    The paper's panel also shows the layers tested alone (EIG-silicone, silicone); a
    campaign holds sensors only. The incompressibility line ν = 0.5 is dotted. Drawn on
    ``ax`` when given (its figure is returned).
    """
    fig, (ax,) = _target(ax, "1d", data.campaign)
    drawn = False
    for direction, color in (("w", "tab:blue"), ("t", "tab:red")):
        _frames(ax, data.poisson, design, direction, "nu_hencky", color)
        drawn |= _mean_curve(ax, data.poisson_mean, design, direction, "hencky", color,
                             f"{_NU[direction]}, mean ± std")  # fmt: skip
    if not drawn:
        _say_missing(ax, f"Poisson's ratios of design {design!r}")
        return fig
    _incompressibility_line(ax)
    ax.set_title(f"Hencky ratios of the sensor dielectric, design {design}", fontsize=10)
    _nu_axes(ax)
    ax.legend(fontsize=8)
    return fig


def _measured_designs(data: FigureData) -> list[str]:
    """Designs with mean ν rows, the standard design first, then in the analysis' order."""
    mean = data.poisson_mean
    have = set() if mean is None or mean.empty else set(mean["design"])
    order = [STANDARD, *(d for d in data.designs if d != STANDARD)]
    return [d for d in order if d in have] + sorted(have - set(order))


def figure_1e(data: FigureData, ax: Axes | None = None) -> Figure:
    """Figure 1e: every measured design's mean Hencky ν_w and ν_t with its linear fit.

    Means are markers (std left out for clarity, as in the paper); the linear fits are the
    analysis' fits (:attr:`DesignData.nu_fits <stretchcap.report.data.DesignData.nu_fits>`); ν = 0.5 dotted. A mean of fewer than three samples is a
    hollow marker, one more than 3 robust σ from its design's fit a red cross
    (:func:`~stretchcap.report.marks.point_marks`). Drawn on ``ax`` when given.
    """
    fig, (ax,) = _target(ax, "1e", data.campaign)
    designs = _measured_designs(data)
    if not designs:
        _say_missing(ax, "Poisson's ratio measurements")
        return fig
    colors = [f"C{i}" for i in range(10)]
    for i, design in enumerate(designs):
        color = colors[i % len(colors)]
        for direction, marker in (("w", "o"), ("t", "^")):
            m = _rows(data.poisson_mean, design=design, direction=direction, definition="hencky")
            if m.empty:
                continue
            shown = data.designs.get(design)
            curve: Any = None if shown is None else shown.nu_fits.get(direction)
            _marked_points(ax, point_marks(m, curve), marker, color,
                           f"{design} {_NU[direction]}")  # fmt: skip
            if curve is not None:
                x = np.linspace(float(m["strain"].min()), float(m["strain"].max()), 50)
                ax.plot(_pct(x), curve(x), color=color, linewidth=1)
    _incompressibility_line(ax)
    ax.set_title("mean Hencky ratios (markers) and linear fits (lines)", fontsize=10)
    _nu_axes(ax)
    ax.legend(fontsize=7, ncol=2)
    return fig


# ---------------------------------------------------------------------------------------------
# capacitance figures (2a, 2b, 2c-e, 3a, 3b)


def _capacitance_panel(
    ax: Axes,
    design: str,
    curves: Iterable[str],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
) -> None:
    """Measured samples, the measured linear fit with its 95 % band, and ``curves``."""
    ax.set_title(design, fontsize=10)
    measured = _rows(capacitance, design=design)
    fit = _rows(models, design=design, curve=MEASURED_FIT)
    if measured.empty and fit.empty:
        _say_missing(ax, f"design {design!r}")
        return
    for i, (_, s) in enumerate(measured.groupby("sample", sort=True)):
        ax.plot(_pct(s["strain"]), s["c_active_pf"], color="0.6", linewidth=0.6,
                label="measured samples" if i == 0 else None)  # fmt: skip
    if not fit.empty:
        ax.plot(_pct(fit["strain"]), fit["capacitance_pf"], color=_MEASURED_COLOR, linewidth=2,
                label="measured, linear fit (to 100 %)")  # fmt: skip
        _band(ax, fit["strain"], fit["lower_pf"], fit["upper_pf"], _MEASURED_COLOR,
              "95 % confidence band of the fit")  # fmt: skip
    missing, labelled = [], False
    for name in curves:
        c = _rows(models, design=design, curve=name)
        if c.empty:
            missing.append(name)
            continue
        color = _COLORS.get(name, "black")
        ax.plot(_pct(c["strain"]), c["capacitance_pf"], color=color, linestyle="--", label=name)
        banded = np.isfinite(c["lower_pf"].to_numpy(float)).any()
        _band(ax, c["strain"], c["lower_pf"], c["upper_pf"], color,
              None if not banded or labelled else "models' 95 % bands (bootstrap)")  # fmt: skip
        labelled |= banded
    _note_missing(ax, missing)
    _limit_to_measured(ax, measured, fit)
    ax.set_xlabel(_STRAIN_LABEL)
    ax.set_ylabel(_C_LABEL)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def _limit_to_measured(ax: Axes, measured: pd.DataFrame, fit: pd.DataFrame) -> None:
    """Scale C to the measurements (+/-25 %), so that a model near a pole (Eq 4) leaves the
    plot, as in the paper, instead of flattening every other curve."""
    parts = [np.asarray(t[c], float) for t, c in ((measured, "c_active_pf"),
             (fit, "upper_pf"), (fit, "lower_pf"), (fit, "capacitance_pf")) if c in t]  # fmt: skip
    values = np.concatenate(parts) if parts else np.array([])
    values = values[np.isfinite(values)]
    if values.size:
        lo, hi = float(values.min()), float(values.max())
        ax.set_ylim(lo - 0.25 * (hi - lo), hi + 0.25 * (hi - lo))


def _residual_panel(
    ax: Axes, design: str, curves: Iterable[str], models: pd.DataFrame | None
) -> None:
    """Each model minus the measured fit, relative to the fit [%], with the fit's own 95 %
    band and a ±3 % guide (so that a 3 % difference stands out)."""
    fit = _rows(models, design=design, curve=MEASURED_FIT)
    if fit.empty:
        _say_missing(ax, f"the measured fit of design {design!r}")
        return
    x, c_fit = fit["strain"].to_numpy(float), fit["capacitance_pf"].to_numpy(float)
    guide = 100.0 * paper.REPORT_RESIDUAL_GUIDE
    ax.axhspan(-guide, guide, color="0.92", zorder=0, label=f"±{guide:g} %")
    ax.axhline(0.0, color=_MEASURED_COLOR, linewidth=1.5)
    _band(ax, x, 100.0 * (fit["lower_pf"].to_numpy(float) / c_fit - 1.0),
          100.0 * (fit["upper_pf"].to_numpy(float) / c_fit - 1.0), _MEASURED_COLOR, None)  # fmt: skip
    largest = 2 * guide
    for name in curves:
        c = _rows(models, design=design, curve=name)
        if c.empty:
            continue
        model = np.interp(x, c["strain"].to_numpy(float), c["capacitance_pf"].to_numpy(float))
        r = 100.0 * (model / c_fit - 1.0)
        ax.plot(_pct(x), r, color=_COLORS.get(name, "black"), linestyle="--")
        largest = max(largest, float(np.nanmax(np.abs(r), initial=0.0)))
    top = min(1.1 * largest, _RESIDUAL_LIMIT)  # a model near a pole (Eq 4) leaves the panel
    ax.set_ylim(-top, top)
    ax.set_xlabel(_STRAIN_LABEL)
    ax.set_ylabel("model − fit [%]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")


def _capacitance_figure(
    paper_figure: str,
    data: FigureData,
    panels: Iterable[tuple[str, Iterable[str]]],
    ax: Axes | Iterable[Axes] | None = None,
    residual: bool = False,
) -> Figure:
    """One capacitance panel per (design, curves); with ``residual`` a residual panel under
    each (when ``ax`` is given: the panels first, then as many residual axes, if any)."""
    panels = list(panels)
    fig, axes = _target(ax, paper_figure, data.campaign, ncols=len(panels), residual=residual)
    main, below = axes[: len(panels)], axes[len(panels) :]
    for a, (design, curves) in zip(main, panels, strict=True):
        _capacitance_panel(a, design, curves, data.capacitance, data.models)
    for a, (design, curves) in zip(below, panels, strict=False):
        _residual_panel(a, design, curves, data.models)
        main[0].set_xlabel("")
    if len(panels) > 1:  # panel letters as the paper's: 2c, 2d, 2e
        for a, letter in zip(main, "cdefgh", strict=False):
            a.set_title(f"{letter}) {a.get_title()}", fontsize=10)
    return fig


def figure_2a(
    data: FigureData,
    design: str = STANDARD,
    ax: Axes | Iterable[Axes] | None = None,
) -> Figure:
    """Figure 2a: the standard design's measured fit (95 % band) against Eqs 4-6 and
    empirical, with a residual panel under it (each model minus the fit, in %).

    ``ax``: one Axes (the capacitance panel alone) or two (capacitance, residuals)."""
    return _capacitance_figure("2a", data, [(design, FIGURE_2A_MODELS)], ax, residual=True)


def figure_2b(
    data: FigureData,
    design: str = STANDARD,
    ax: Axes | None = None,
) -> Figure:
    """Figure 2b: the empirical models (measured ν_t, or ν_t = K − ν_w) against the fit."""
    return _capacitance_figure("2b", data, [(design, EMPIRICAL_MODELS)], ax)


def figure_2cde(
    data: FigureData,
    designs: tuple[str, str, str] = FIGURE_2CDE_DESIGNS,
    ax: Iterable[Axes] | None = None,
) -> Figure:
    """Figures 2c-e: the empirical models for the half-length, half-width, double-thickness
    (``ax``: three Axes)."""
    return _capacitance_figure("2c–e", data, [(d, EMPIRICAL_MODELS) for d in designs], ax)


def figure_3a(
    data: FigureData,
    design: str = FIGURE_3A_DESIGN,
    ax: Axes | None = None,
) -> Figure:
    """Figure 3a: a prediction from the standard ν, without and with the transition correction."""
    curves = (STANDARD_NU, TRANSITION_CORRECTED)
    return _capacitance_figure("3a", data, [(design, curves)], ax)


def figure_3b(
    data: FigureData,
    design: str = FIGURE_3B_DESIGN,
    ax: Axes | None = None,
) -> Figure:
    """Figure 3b: a prediction from the standard ν and from ν extrapolated to the thickness."""
    curves = (STANDARD_NU, THICKNESS_EXTRAPOLATED, LAMINATE)
    return _capacitance_figure("3b", data, [(design, curves)], ax)


# ---------------------------------------------------------------------------------------------
# all figures: one registry


@dataclass(frozen=True)
class ReportFigure:
    """One figure of the report, as registered (:func:`register_figure`).

    Attributes
    ----------
    name : str
        ``figure_<label>``: the file name in ``figures/`` and the report's anchor.
    draw : callable
        ``draw(data)`` → Figure, ``data`` a :class:`~stretchcap.report.data.FigureData`.
    designs : tuple of str or None
        The designs it shows; None for every measured one.
    tables : tuple of str
        The tables it reads (of :data:`~stretchcap.report.data.TABLES`): with
        :attr:`designs`, what its task is sent (:meth:`FigureData.subset
        <stretchcap.report.data.FigureData.subset>`) and its cache key hashes.
    shows_nu : bool
        Whether it shows Poisson's ratios (its caption then counts the width and thickness
        samples).
    caption : str
        Its caption, without the campaign (the report adds it).
    recreates : bool
        Whether it recreates a figure of the paper (its caption then says which).
    applies : callable or None
        ``applies(data)``: whether the campaign has what it shows (None: every campaign);
        a figure that does not apply is neither drawn nor shown (:func:`figures_for`).
    """

    name: str
    draw: Callable[[FigureData], Figure]
    designs: tuple[str, ...] | None
    shows_nu: bool
    caption: str
    recreates: bool = True
    applies: Callable[[FigureData], bool] | None = None
    tables: tuple[str, ...] = TABLES

    def inputs(self, data: FigureData) -> FigureData:
        """What it draws of ``data``: its designs' rows of its tables."""
        return data.subset(self.designs, self.tables)


REPORT_FIGURES: dict[str, ReportFigure] = {}
"""The report's figures by name, in the order the report shows them."""


def register_figure(
    name: str,
    draw: Callable[..., Figure],
    *,
    designs: tuple[str, ...] | None,
    shows_nu: bool,
    caption: str,
    recreates: bool = True,
    applies: Callable[[FigureData], bool] | None = None,
    tables: tuple[str, ...] = TABLES,
) -> ReportFigure:
    """Add a figure to the report: drawn by ``write_figures`` into ``figures/<name>.png``
    (and ``.svg``), cached by its key, shown in ``report.html`` and the docs' gallery.

    Raises
    ------
    ValueError
        ``name`` is taken or not ``figure_<label>``, ``draw`` is not callable, the caption
        is empty, or ``tables`` names a table not in
        :data:`~stretchcap.report.data.TABLES` (a programming error: registrations run at
        import).
    """
    if not name.startswith("figure_") or not name[len("figure_") :].isalnum():
        raise ValueError(f"register_figure: name {name!r} must be figure_<label>")
    if name in REPORT_FIGURES:
        raise ValueError(f"register_figure: {name!r} is already registered")
    if not callable(draw):
        raise ValueError(f"register_figure({name!r}): draw is not callable")
    if not caption.strip():
        raise ValueError(f"register_figure({name!r}): the caption is empty")
    if unknown := sorted(set(tables) - set(TABLES)):
        raise ValueError(f"register_figure({name!r}): no table {unknown}; tables are {TABLES}")
    entry = ReportFigure(name, draw, designs, shows_nu, caption, recreates, applies,
                         tuple(tables))  # fmt: skip
    REPORT_FIGURES[name] = entry
    return entry


def figures_for(data: FigureData) -> tuple[str, ...]:
    """The names of the figures that apply to a campaign's ``data``, in report order."""
    return tuple(name for name, f in REPORT_FIGURES.items() if f.applies is None or f.applies(data))


class _Field(Mapping[str, Any]):
    """A read-only view of one field of every :data:`REPORT_FIGURES` entry, by name."""

    def __init__(self, field: str) -> None:
        self._field = field

    def __getitem__(self, name: str) -> Any:
        return getattr(REPORT_FIGURES[name], self._field)

    def __iter__(self) -> Iterator[str]:
        return iter(REPORT_FIGURES)

    def __len__(self) -> int:
        return len(REPORT_FIGURES)


FIGURES: Mapping[str, Callable[..., Figure]] = _Field("draw")
"""Figure name → drawing function of a :class:`~stretchcap.report.data.FigureData`, read from :data:`REPORT_FIGURES`."""

CAPTIONS: Mapping[str, str] = _Field("caption")
"""Figure name → caption text (without the campaign, which the report adds), read from
:data:`REPORT_FIGURES`."""


register_figure(
    "figure_1c",
    figure_1c,
    tables=("poisson", "poisson_mean"),
    designs=(STANDARD,),
    shows_nu=True,
    caption=(
        "Poisson's ratio in width of the standard design's dielectric by the linear-elastic "
        "(Cauchy, Eq 2) and the hyperelastic (Hencky, Eq 3) definition, mean ± one standard "
        "deviation over the width samples (shaded), every frame as a dot. The paper's Figure "
        "1c shows silicone alone; a campaign holds sensors, so the standard sensor is shown."
    ),
)

register_figure(
    "figure_1d",
    figure_1d,
    tables=("poisson", "poisson_mean"),
    designs=(STANDARD,),
    shows_nu=True,
    caption=(
        "Hencky ν_w and ν_t of the standard design's dielectric as part of the sensor, mean ± "
        "one standard deviation (shaded), frames as dots; the incompressibility ν = 0.5 is "
        "the black dotted line. The paper also shows the layers tested alone, which a sensor "
        "campaign does not hold."
    ),
)

register_figure(
    "figure_1e",
    figure_1e,
    tables=("poisson_mean",),
    designs=None,
    shows_nu=True,
    caption=(
        "Mean Hencky ν_w (circles) and ν_t (triangles) of every design measured, with the "
        "analysis' linear fits (lines); standard deviations left out for clarity as in the "
        "paper (see Figure 1d and the poisson table); ν = 0.5 dotted. A mean resting on fewer "
        "than three samples is hollow; one more than 3 robust σ (1.4826 × MAD of the "
        "residuals) from its design's fit is a red cross."
    ),
)

register_figure(
    "figure_2a",
    figure_2a,
    tables=("capacitance", "models"),
    designs=(STANDARD,),
    shows_nu=False,
    caption=(
        "Capacitance of the standard design: the samples (grey), the linear fit of the "
        "measured capacitance to 100 % extrapolated to the largest strain (blue) with its 95 "
        "% confidence band (light blue), and the models: isotropic (Eq 6), linear-elastic (Eq "
        "4), hyperelastic with constant ν at 5 % and its incompressible form (Eq 5), and the "
        "empirical model (Eq 5 with the fitted ν(ε)); model bands are bootstrap 95 % bands "
        "where computed. Under it each model minus the measured fit relative to the fit [%], "
        "with the fit's band and a ±3 % guide (grey)."
    ),
)

register_figure(
    "figure_2b",
    figure_2b,
    tables=("capacitance", "models"),
    designs=(STANDARD,),
    shows_nu=False,
    caption=(
        "The empirical models of the standard design: ν_w and ν_t both from their linear "
        "fits, and ν_t = K − ν_w(ε) (near incompressibility), against the measured fit and "
        "its 95 % band."
    ),
)

register_figure(
    "figure_2cde",
    figure_2cde,
    tables=("capacitance", "models"),
    designs=FIGURE_2CDE_DESIGNS,
    shows_nu=False,
    caption=(
        "The empirical models against the measured capacitance of the half-length (c), "
        "half-width (d) and double-thickness (e) designs, each from its own fitted ν; "
        "measured fit with its 95 % band."
    ),
)

register_figure(
    "figure_3a",
    figure_3a,
    tables=("capacitance", "models"),
    designs=(FIGURE_3A_DESIGN,),
    shows_nu=False,
    caption=(
        "Prediction without Poisson's ratio measurements for the quarter-length, half-width "
        "design: from the standard design's ν, and with the transition-area correction "
        "(transition strain 0.5 × gauge strain), against the measured fit and its 95 % band."
    ),
)

register_figure(
    "figure_3b",
    figure_3b,
    tables=("capacitance", "models"),
    designs=(FIGURE_3B_DESIGN,),
    shows_nu=False,
    caption=(
        "Prediction without Poisson's ratio measurements for the half-thickness design: from "
        "the standard design's ν, and from ν extrapolated to its dielectric thickness (and "
        "the laminate model where the campaign has it), against the measured fit and its 95 % "
        "band."
    ),
)


def sample_counts(name: str, data: FigureData) -> str:
    """The number of samples behind figure ``name``, for its caption: per design shown,
    ``n`` (and for the ν figures, the width and thickness samples)."""
    entry = REPORT_FIGURES.get(name)
    shown, nu = (entry.designs, entry.shows_nu) if entry else (None, False)
    designs = data.designs
    names = [d for d in (shown or designs) if d in designs]
    if nu and shown is None:
        names = [d for d in names if designs[d].measure_poisson]
    parts = []
    for d in names:
        n = designs[d].n_samples
        text = f"{d}: n = {'?' if n is None else n}"
        if nu:
            got = designs[d].nu_samples
            counts = [f"{symbol} from {got[key]}"
                      for key, symbol in (("w", "ν_w"), ("t", "ν_t")) if key in got]  # fmt: skip
            text += f" ({', '.join(counts)})" if counts else ""
        parts.append(text)
    return "Samples: " + ("; ".join(parts) if parts else "none") + "."


def make_figures(data: FigureData, titles: bool = True) -> dict[str, Figure]:
    """Every figure of :data:`FIGURES` that applies (:func:`figures_for`), drawn from the
    campaign's ``data`` (without their titles unless ``titles``): each from what its task
    would be sent (:meth:`ReportFigure.inputs`), as :func:`~stretchcap.report.files.write_figures`
    draws it."""
    figures = {
        name: REPORT_FIGURES[name].draw(REPORT_FIGURES[name].inputs(data))
        for name in figures_for(data)
    }
    return figures if titles else {name: drop_titles(f) for name, f in figures.items()}
