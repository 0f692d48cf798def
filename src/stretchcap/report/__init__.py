"""Figures that recreate the paper's Figures 1c-3b for a campaign, and a self-contained report.

Each ``figure_*`` function draws one of the paper's figures from the analysis outputs of a
campaign (``results.json`` as a dict and the tidy tables ``poisson.csv``, the mean ν table,
``capacitance.csv`` and ``models.csv`` as DataFrames, see ``docs/report.md``) and returns a
:class:`matplotlib.figure.Figure` built without pyplot, so no global state is touched.
Titles say which paper figure is recreated and for which campaign.

Units: the tables hold engineering strain as a fraction (1.5 = 150 %) and capacitance in
pF; the axes show strain in % and capacitance in pF. A design or curve that the campaign
lacks leaves its panel saying so instead of failing.

:func:`write_figures` writes every figure as PNG and SVG; :func:`write_report` writes one
HTML file with the figures embedded as base64 PNG, inline CSS and no external resources,
with the per-design summary, the excluded samples and the analysis settings.

Reference: Rijkers et al., "Nonlinear Poisson's ratio for modeling hyperelastic capacitive
sensors" (the paper in ``shared/paper``), Figures 1-3.
"""

from __future__ import annotations

import base64
import io
import json
import shutil
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap.errors import StretchcapError
from stretchcap.pipeline.figure_cache import FIGURE_CACHE, cached_keys, figure_keys
from stretchcap.pipeline.results import (
    EMPIRICAL,
    ISOTROPIC,
    LAMINATE,
    MEASURED_FIT,
    STANDARD,
    STANDARD_NU,
    THICKNESS_EXTRAPOLATED,
    TRANSITION_CORRECTED,
)
from stretchcap.pipeline.table import fit_text, number_text
from stretchcap.report._html import _e, _table
from stretchcap.report.cycles import cycles_section

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn: a cached rerun skips it
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "cycles_section",
    "figure_1c",
    "figure_1d",
    "figure_1e",
    "figure_2a",
    "figure_2b",
    "figure_2cde",
    "figure_3a",
    "figure_3b",
    "FIGURES",
    "CAPTIONS",
    "make_figures",
    "write_figures",
    "write_report",
    "STANDARD",
]

PNG_DPI = 120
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

_NU = {"w": r"$\nu_\mathrm{w}$", "t": r"$\nu_\mathrm{t}$"}
_STRAIN_LABEL = r"strain $\varepsilon_\mathrm{L}$ [%]"
_C_LABEL = "capacitance C [pF]"


# ---------------------------------------------------------------------------------------------
# small helpers


def _campaign(results: Mapping[str, Any]) -> str:
    return str(results.get("campaign") or "(unnamed)")


def _new_figure(paper_figure: str, results: Mapping[str, Any], ncols: int = 1) -> Figure:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(_PANEL[0] * (0.75 if ncols > 1 else 1) * ncols, _PANEL[1]))
    fig.set_layout_engine("constrained")
    fig.suptitle(
        f"Recreates Figure {paper_figure} of the paper for campaign {_campaign(results)}",
        fontsize=11,
    )
    fig.subplots(1, ncols, squeeze=False)
    return fig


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


def _design(results: Mapping[str, Any], design: str) -> Mapping[str, Any] | None:
    return (results.get("designs") or {}).get(design)


def _fit_curve(results: Mapping[str, Any], design: str, direction: str) -> Any:
    """The design's linear Hencky fit of ν_<direction> as a PoissonCurve, or None."""
    from stretchcap.poisson import PoissonCurve

    info = _design(results, design) or {}
    fit = ((info.get("poisson") or {}).get(f"nu_{direction}") or {}).get("hencky")
    if not fit or not fit.get("coefficients"):
        return None
    try:
        return PoissonCurve.from_dict(fit)
    except StretchcapError:
        return None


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


def figure_1c(
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None,
    poisson_mean: pd.DataFrame | None,
    design: str = STANDARD,
) -> Figure:
    """Figure 1c: the linear-elastic (Cauchy, Eq 2) and hyperelastic (Hencky, Eq 3) ν_w.

    The paper shows silicone alone; here the campaign's ``design`` (the standard sensor's
    dielectric) is shown, mean ± std over its width samples, with every frame as a point.
    """
    fig = _new_figure("1c", results)
    ax = fig.axes[0]
    drawn = False
    for definition, color, name in (("cauchy", "tab:orange", "Cauchy (Eq 2)"),
                                    ("hencky", "tab:blue", "Hencky (Eq 3)")):  # fmt: skip
        _frames(ax, poisson, design, "w", f"nu_{definition}", color)
        drawn |= _mean_curve(ax, poisson_mean, design, "w", definition, color,
                             f"{name}, mean ± std")  # fmt: skip
    if not drawn:
        _say_missing(ax, f"width samples of design {design!r}")
        return fig
    ax.set_title(f"{_NU['w']} by definition, design {design} (paper: silicone)", fontsize=10)
    _nu_axes(ax)
    ax.legend(fontsize=8)
    return fig


def figure_1d(
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None,
    poisson_mean: pd.DataFrame | None,
    design: str = STANDARD,
) -> Figure:
    """Figure 1d: Hencky ν_w and ν_t of the standard design's dielectric, mean ± std.

    The paper's panel also shows the layers tested alone (EIG-silicone, silicone); a
    campaign holds sensors only. The incompressibility line ν = 0.5 is dotted.
    """
    fig = _new_figure("1d", results)
    ax = fig.axes[0]
    drawn = False
    for direction, color in (("w", "tab:blue"), ("t", "tab:red")):
        _frames(ax, poisson, design, direction, "nu_hencky", color)
        drawn |= _mean_curve(ax, poisson_mean, design, direction, "hencky", color,
                             f"{_NU[direction]}, mean ± std")  # fmt: skip
    if not drawn:
        _say_missing(ax, f"Poisson's ratios of design {design!r}")
        return fig
    _incompressibility_line(ax)
    ax.set_title(f"Hencky ratios of the sensor dielectric, design {design}", fontsize=10)
    _nu_axes(ax)
    ax.legend(fontsize=8)
    return fig


def _measured_designs(results: Mapping[str, Any], poisson_mean: pd.DataFrame | None) -> list[str]:
    """Designs with mean ν rows, the standard design first, then in results' order."""
    have = set() if poisson_mean is None or poisson_mean.empty else set(poisson_mean["design"])
    order = [STANDARD, *(d for d in (results.get("designs") or {}) if d != STANDARD)]
    return [d for d in order if d in have] + sorted(have - set(order))


def figure_1e(
    results: Mapping[str, Any],
    poisson_mean: pd.DataFrame | None,
) -> Figure:
    """Figure 1e: every measured design's mean Hencky ν_w and ν_t with its linear fit.

    Means are markers (std left out for clarity, as in the paper); the linear fits are the
    analysis' fits in ``results``; ν = 0.5 dotted.
    """
    fig = _new_figure("1e", results)
    ax = fig.axes[0]
    designs = _measured_designs(results, poisson_mean)
    if not designs:
        _say_missing(ax, "Poisson's ratio measurements")
        return fig
    colors = [f"C{i}" for i in range(10)]
    for i, design in enumerate(designs):
        color = colors[i % len(colors)]
        for direction, marker in (("w", "o"), ("t", "^")):
            m = _rows(poisson_mean, design=design, direction=direction, definition="hencky")
            if m.empty:
                continue
            ax.plot(_pct(m["strain"]), m["mean"], linestyle="none", marker=marker,
                    markersize=4, color=color, label=f"{design} {_NU[direction]}")  # fmt: skip
            curve = _fit_curve(results, design, direction)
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


def _capacitance_figure(
    paper_figure: str,
    results: Mapping[str, Any],
    panels: Iterable[tuple[str, Iterable[str]]],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
) -> Figure:
    panels = list(panels)
    fig = _new_figure(paper_figure, results, ncols=len(panels))
    for ax, (design, curves) in zip(fig.axes, panels, strict=True):
        _capacitance_panel(ax, design, curves, capacitance, models)
    if len(panels) > 1:  # panel letters as the paper's: 2c, 2d, 2e
        for ax, letter in zip(fig.axes, "cdefgh", strict=False):
            ax.set_title(f"{letter}) {ax.get_title()}", fontsize=10)
    return fig


def figure_2a(
    results: Mapping[str, Any],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
    design: str = STANDARD,
) -> Figure:
    """Figure 2a: the standard design's measured fit (95 % band) against Eqs 4-6 and empirical."""
    return _capacitance_figure("2a", results, [(design, FIGURE_2A_MODELS)], capacitance, models)


def figure_2b(
    results: Mapping[str, Any],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
    design: str = STANDARD,
) -> Figure:
    """Figure 2b: the empirical models (measured ν_t, or ν_t = K − ν_w) against the fit."""
    return _capacitance_figure("2b", results, [(design, EMPIRICAL_MODELS)], capacitance, models)


def figure_2cde(
    results: Mapping[str, Any],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
    designs: tuple[str, str, str] = ("half-length", "half-width", "double-thickness"),
) -> Figure:
    """Figures 2c-e: the empirical models for the half-length, half-width, double-thickness."""
    return _capacitance_figure(
        "2c–e", results, [(d, EMPIRICAL_MODELS) for d in designs], capacitance, models
    )


def figure_3a(
    results: Mapping[str, Any],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
    design: str = "quarter-length-half-width",
) -> Figure:
    """Figure 3a: a prediction from the standard ν, without and with the transition correction."""
    curves = (STANDARD_NU, TRANSITION_CORRECTED)
    return _capacitance_figure("3a", results, [(design, curves)], capacitance, models)


def figure_3b(
    results: Mapping[str, Any],
    capacitance: pd.DataFrame | None,
    models: pd.DataFrame | None,
    design: str = "half-thickness",
) -> Figure:
    """Figure 3b: a prediction from the standard ν and from ν extrapolated to the thickness."""
    curves = (STANDARD_NU, THICKNESS_EXTRAPOLATED, LAMINATE)
    return _capacitance_figure("3b", results, [(design, curves)], capacitance, models)


# ---------------------------------------------------------------------------------------------
# all figures

FIGURES: Mapping[str, Callable[..., Figure]] = {
    "figure_1c": lambda r, p, pm, c, m: figure_1c(r, p, pm),
    "figure_1d": lambda r, p, pm, c, m: figure_1d(r, p, pm),
    "figure_1e": lambda r, p, pm, c, m: figure_1e(r, pm),
    "figure_2a": lambda r, p, pm, c, m: figure_2a(r, c, m),
    "figure_2b": lambda r, p, pm, c, m: figure_2b(r, c, m),
    "figure_2cde": lambda r, p, pm, c, m: figure_2cde(r, c, m),
    "figure_3a": lambda r, p, pm, c, m: figure_3a(r, c, m),
    "figure_3b": lambda r, p, pm, c, m: figure_3b(r, c, m),
}
"""Figure name → drawing function of (results, poisson, poisson_mean, capacitance, models)."""

CAPTIONS: Mapping[str, str] = {
    "figure_1c": "Poisson's ratio in width of the standard design's dielectric by the linear-"
    "elastic (Cauchy, Eq 2) and the hyperelastic (Hencky, Eq 3) definition, mean ± one standard "
    "deviation over the width samples (shaded), every frame as a dot. The paper's Figure 1c "
    "shows silicone alone; a campaign holds sensors, so the standard sensor is shown.",
    "figure_1d": "Hencky ν_w and ν_t of the standard design's dielectric as part of the sensor, "
    "mean ± one standard deviation (shaded), frames as dots; the incompressibility ν = 0.5 is "
    "the black dotted line. The paper also shows the layers tested alone, which a sensor "
    "campaign does not hold.",
    "figure_1e": "Mean Hencky ν_w (circles) and ν_t (triangles) of every design measured, with "
    "the analysis' linear fits (lines); standard deviations left out for clarity as in the "
    "paper (see Figure 1d and the poisson table); ν = 0.5 dotted.",
    "figure_2a": "Capacitance of the standard design: the samples (grey), the linear fit of the "
    "measured capacitance to 100 % extrapolated to the largest strain (blue) with its 95 % "
    "confidence band (light blue), and the models: isotropic (Eq 6), linear-elastic (Eq 4), "
    "hyperelastic with constant ν at 5 % and its incompressible form (Eq 5), and the empirical "
    "model (Eq 5 with the fitted ν(ε)); model bands are bootstrap 95 % bands where computed.",
    "figure_2b": "The empirical models of the standard design: ν_w and ν_t both from their "
    "linear fits, and ν_t = K − ν_w(ε) (near incompressibility), against the measured fit and "
    "its 95 % band.",
    "figure_2cde": "The empirical models against the measured capacitance of the half-length "
    "(c), half-width (d) and double-thickness (e) designs, each from its own fitted ν; measured "
    "fit with its 95 % band.",
    "figure_3a": "Prediction without Poisson's ratio measurements for the quarter-length, "
    "half-width design: from the standard design's ν, and with the transition-area correction "
    "(transition strain 0.5 × gauge strain), against the measured fit and its 95 % band.",
    "figure_3b": "Prediction without Poisson's ratio measurements for the half-thickness design: "
    "from the standard design's ν, and from ν extrapolated to its dielectric thickness (and "
    "the laminate model where the campaign has it), against the measured fit and its 95 % band.",
}
"""Figure name → caption text (without the campaign, which the report adds)."""


def make_figures(
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None = None,
    poisson_mean: pd.DataFrame | None = None,
    capacitance: pd.DataFrame | None = None,
    models: pd.DataFrame | None = None,
) -> dict[str, Figure]:
    """Every figure of :data:`FIGURES`, drawn from the campaign's results and tables."""
    return {
        name: draw(results, poisson, poisson_mean, capacitance, models)
        for name, draw in FIGURES.items()
    }


def _draw_to_files(
    name: str,
    results: Mapping[str, Any],
    tables: tuple[pd.DataFrame | None, ...],
    png: Path,
    svg: Path,
) -> None:
    """Draw figure ``name`` and write its PNG (120 dpi) and SVG (in a worker, or here)."""
    fig = FIGURES[name](results, *tables)
    fig.savefig(png, dpi=PNG_DPI)
    fig.set_layout_engine("none")  # keep the layout the PNG computed: half the time
    fig.savefig(svg)


def write_figures(
    figures_dir: str | Path,
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None = None,
    poisson_mean: pd.DataFrame | None = None,
    capacitance: pd.DataFrame | None = None,
    models: pd.DataFrame | None = None,
    previous: str | Path | None = None,
    pool: Executor | None = None,
) -> dict[str, tuple[Path, Path]]:
    """Write every figure as ``<name>.png`` (120 dpi) and ``<name>.svg`` into ``figures_dir``.

    Parameters
    ----------
    figures_dir : path
    results, poisson, poisson_mean, capacitance, models
        What the figures show (:func:`make_figures`).
    previous : path, optional
        The figures folder of an earlier run: a figure whose key
        (:func:`~stretchcap.pipeline.figure_cache.figure_keys`) matches its
        ``.cache.json`` entry is copied from there instead of drawn (matplotlib is then not
        imported at all). ``figures_dir/.cache.json`` records the keys of this run.
    pool : Executor, optional
        Worker processes to draw the figures in, in parallel (the analysis's pool).

    Returns
    -------
    dict
        Figure name → (PNG path, SVG path).
    """
    out = Path(figures_dir)
    out.mkdir(parents=True, exist_ok=True)
    old = None if previous is None else Path(previous)
    cached = cached_keys(old)
    tables = (poisson, poisson_mean, capacitance, models)
    paths = {}
    keys = figure_keys(FIGURES, PNG_DPI, results, *tables)
    pending: list[Future[None]] = []
    for name in FIGURES:
        png, svg = out / f"{name}.png", out / f"{name}.svg"
        paths[name] = (png, svg)
        if old is not None and cached.get(name) == keys[name]:
            try:
                shutil.copyfile(old / png.name, png)
                shutil.copyfile(old / svg.name, svg)
                continue
            except OSError:  # a file of the earlier run is gone: draw it again
                pass
        if pool is None:
            _draw_to_files(name, results, tables, png, svg)
        else:
            from stretchcap.pipeline.runner import signals_deferred

            with signals_deferred():  # the pool may fork its workers now
                pending.append(pool.submit(_draw_to_files, name, results, tables, png, svg))
    for future in pending:
        future.result()  # a figure that failed raises here
    (out / FIGURE_CACHE).write_text(json.dumps(keys, indent=1), encoding="utf-8")
    return paths


# ---------------------------------------------------------------------------------------------
# report.html

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;max-width:70em;margin:2em auto;
padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:2em}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f0f3f7}td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:1.5em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444;max-width:60em}.meta{color:#555}code{font-size:.9em}
"""


def _percent(value: Any) -> str:
    return number_text(None if value is None else 100.0 * float(value), "{:+.1f} %")


def _strain_pct(value: Any) -> str:
    return number_text(None if value is None else 100.0 * float(value), "{:.0f} %")


def _summary_table(
    designs: Mapping[str, Mapping[str, Any]], manifest: Mapping[str, int] | None = None
) -> str:
    rows = []
    for name, d in designs.items():
        p = d.get("poisson") or {}
        fits = [((p.get(key) or {}).get("hencky")) for key in ("nu_w", "nu_t", "sum")]
        source = p.get("source_text", p.get("source", "—"))  # schema 1 held the text in source
        n = d.get("n_samples", "—")
        named = (manifest or {}).get(name)
        n_text = f"{n} of {named} (see excluded samples)" if named and named != n else n
        rows.append(
            [(_e(name), False), (_e(n_text), True), (_e(source), False),
             (number_text(d.get("c0_pf"), "{:.2f}"), True), (_strain_pct(d.get("max_strain")), True),
             (number_text(d.get("gauge_factor"), "{:.3f}"), True)]
            + [(_e(fit_text(f)), False) for f in fits]
        )  # fmt: skip
    header = ["design", "n", "ν source", "C0 [pF]", "max strain", "gauge factor",
              "ν_w (Hencky)", "ν_t (Hencky)", "ν_w + ν_t"]  # fmt: skip
    return _table(header, rows)


def _model_table(designs: Mapping[str, Mapping[str, Any]]) -> str:
    rows = [
        [(_e(name), False), (_e(model), False),
         (_percent(err.get("capacitance_error_at_max")), True),
         (_percent(err.get("strain_error_at_max")), True)]
        for name, d in designs.items()
        for model, err in (d.get("models") or {}).items()
    ]  # fmt: skip
    if not rows:
        return "<p>No model was evaluated.</p>"
    header = ["design", "model", "capacitance error at max strain",
              "error of the strain read at max strain"]  # fmt: skip
    return _table(header, rows)


def _excluded_table(results: Mapping[str, Any]) -> str:
    """Samples left out (per design, then any others the results name) and designs left out."""
    designs = results.get("designs") or {}
    listed = {
        (name, str(sample)): reason
        for name, d in designs.items()
        for sample, reason in (d.get("excluded") or {}).items()
    }
    named = {sample for _, sample in listed}
    for sample, reason in (results.get("excluded_samples") or {}).items():
        if str(sample) not in named:
            listed[("—", str(sample))] = reason
    for name, reason in (results.get("design_errors") or {}).items():
        listed[(str(name), "(the whole design)")] = reason
    if not listed:
        return "<p>No sample was excluded.</p>"
    rows = [[(_e(d), False), (_e(s), False), (_e(r), False)] for (d, s), r in listed.items()]
    return _table(["design", "sample", "reason"], rows)


def _notes_table(
    designs: Mapping[str, Mapping[str, Any]], samples: Mapping[str, Any] | None = None
) -> str:
    """Per-sample notes of the analysis (frames flagged and left out, failed plausibility
    checks, ...), when it made any: from ``samples`` (schema 3, excluded samples too), else
    from the designs' entries."""
    if samples:
        per = [(str(e.get("design", "—")), str(sid), e.get("notes") or [])
               for sid, e in samples.items()]  # fmt: skip
    else:
        per = [(name, str(sample), notes) for name, d in designs.items()
               for sample, notes in (d.get("notes") or {}).items()]  # fmt: skip
    rows = [
        [(_e(name), False), (_e(sample), False), (_e(note), False)]
        for name, sample, notes in per
        for note in ([notes] if isinstance(notes, str) else notes)
    ]
    return "" if not rows else "<h3>Notes</h3>" + _table(["design", "sample", "note"], rows)


def _flatten(value: Any, prefix: str = "") -> list[tuple[str, Any]]:
    if isinstance(value, Mapping) and value:
        return [kv for k, v in value.items() for kv in _flatten(v, f"{prefix}{k}.")]
    return [(prefix.rstrip("."), value)]


def _settings_table(settings: Mapping[str, Any] | None) -> str:
    if not settings:
        return "<p>No settings recorded.</p>"
    rows = [
        [(f"<code>{_e(k)}</code>", False), (f"<code>{_e(json.dumps(v, default=str))}</code>", False)]
        for k, v in _flatten(settings)
    ]  # fmt: skip
    return _table(["setting", "value"], rows)


def _png_bytes(figure: Figure | Path | str | tuple[Any, ...]) -> bytes:
    if hasattr(figure, "savefig"):  # a matplotlib Figure (not imported for a path)
        buf = io.BytesIO()
        figure.savefig(buf, format="png", dpi=PNG_DPI)
        return buf.getvalue()
    path = Path(figure[0] if isinstance(figure, tuple) else figure)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise StretchcapError(f"figure {path}: cannot read it ({exc.strerror})") from None


def _figure_html(name: str, figure: Any, campaign: str) -> str:
    data = base64.b64encode(_png_bytes(figure)).decode("ascii")
    paper = name.removeprefix("figure_").replace("cde", "c–e")
    caption = f"Recreates Figure {paper} of the paper for campaign {campaign}. "
    caption += CAPTIONS.get(name, "")
    return (
        f'<figure id="{_e(name)}"><img src="data:image/png;base64,{data}" '
        f'alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'
    )


def write_report(
    path: str | Path,
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None = None,
    poisson_mean: pd.DataFrame | None = None,
    capacitance: pd.DataFrame | None = None,
    models: pd.DataFrame | None = None,
    figures: Mapping[str, Figure | Path | str | tuple[Any, ...]] | None = None,
) -> Path:
    """Write ``report.html``: one self-contained file with figures, tables and settings.

    Parameters
    ----------
    path : str or path-like
        The HTML file to write.
    results : dict
        The campaign's results (the ``results.json`` schema).
    poisson, poisson_mean, capacitance, models : pandas.DataFrame, optional
        The tidy tables; used to draw the figures when ``figures`` is not given.
    figures : mapping, optional
        Figure name → Figure, PNG path, or (PNG, SVG) paths as :func:`write_figures` returns;
        drawn from the tables when omitted.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    from stretchcap.pipeline.prediction import prediction_section as _prediction_section

    if figures is None:
        figures = make_figures(results, poisson, poisson_mean, capacitance, models)
    campaign = _campaign(results)
    designs = results.get("designs") or {}
    meta = (
        f"stretchcap {_e(results.get('stretchcap_version', '?'))} · results schema "
        f"{_e(results.get('schema_version', '?'))} · strain errors are of the strain a "
        "controller would read through the model, relative to the measured fit's strain"
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>stretchcap report: {_e(campaign)}</title><style>{_CSS}</style></head><body>",
        f"<h1>stretchcap report: campaign {_e(campaign)}</h1>",
        f'<p class="meta">{meta}</p>',
        "<h2>Excluded samples</h2>",
        _excluded_table(results),
        _notes_table(designs, results.get("samples")),
        "<h2>Summary per design</h2>",
        "<p>Hencky Poisson's ratios as linear fits ν(ε) = a + b ε (ε strain as a fraction), "
        "± the coefficients' standard errors.</p>",
        _summary_table(designs, results.get("manifest_samples")),
        "<h2>Models at the largest strain</h2>",
        "<p>Relative errors against the measured capacitance's linear fit (−14 % = 14 % low).</p>",
        _model_table(designs),
        cycles_section(designs),
        _prediction_section(results),
        "<h2>Figures</h2>",
        *(_figure_html(name, fig, campaign) for name, fig in figures.items()),
        "<h2>Settings used</h2>",
        _settings_table(results.get("settings")),
        "</body></html>",
    ]
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(parts), encoding="utf-8")
    return out
