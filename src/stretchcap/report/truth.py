"""The report's figure of a physical-lab campaign: every model and ν against the solved sensor.

A campaign of ``stretchcap simulate --physics fe`` holds ``truth/physics.json``; the analysis
then puts each design's solve, up to its largest strain, in ``results.json`` as
``designs.NAME.truth_curve`` (:mod:`stretchcap.pipeline.physics_truth`). :func:`figure_truth`
draws, per design that has it, C/C0 of each model (the models table's curves over the
design's ``c0_pf``) against the solve's, and the measured Hencky ν_w and ν_t (the analysis'
fits) against the solve's section means and free-edge values. The figure is registered for
campaigns that hold the truth only (``applies``); a lumped campaign's report has no such
figure. This is not one of the paper's figures (the paper had no solved sensor).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap.report._plot import (
    _COLORS,
    _NU,
    _PANEL,
    _STRAIN_LABEL,
    EMPIRICAL_MODELS,
    FIGURE_2A_MODELS,
    _pct,
    _rows,
)
from stretchcap.report.data import DesignData, FigureData
from stretchcap.report.figures import register_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["figure_truth", "has_truth", "TRUTH_MODELS"]

TRUTH_MODELS = (*FIGURE_2A_MODELS, *EMPIRICAL_MODELS[1:])
"""The models drawn against the solve: Figure 2a's and the incompressible empirical one."""


def _solved(data: FigureData) -> dict[str, tuple[DesignData, Mapping[str, Any]]]:
    return {n: (d, d.truth_curve) for n, d in data.designs.items() if d.truth_curve is not None}


def has_truth(data: FigureData) -> bool:
    """Whether any design of ``data`` carries the solved sensor's curves."""
    return bool(_solved(data))


def _measured_nu(design: DesignData, direction: str, strain: np.ndarray) -> np.ndarray:
    fit = design.nu_fits.get(direction)
    if fit is None:
        return np.full(strain.shape, np.nan)
    return np.polynomial.polynomial.polyval(strain, fit.coefficients)


def figure_truth(data: FigureData) -> Figure:
    """Per design with a solve: C/C0 of each model and of the solve (left), ν measured
    against the solve's mean and free edge (right)."""
    from matplotlib.figure import Figure

    solved, models = _solved(data), data.models
    fig = Figure(figsize=(_PANEL[0] * 1.5, _PANEL[1] * max(len(solved), 1) * 0.8))
    fig.set_layout_engine("constrained")
    fig.suptitle(
        f"The models against the solved sensor (physical lab)\ncampaign {data.campaign}",
        fontsize=11,
    )
    axes = fig.subplots(max(len(solved), 1), 2, squeeze=False)
    for (name, (d, curve)), (ax_c, ax_nu) in zip(solved.items(), axes, strict=False):
        strain = np.asarray(curve["strain"], dtype=float)
        ax_c.plot(_pct(strain), curve["c_over_c0"], color="black", linewidth=2,
                  label="solved sensor (FE)")  # fmt: skip
        c0 = d.c0_pf
        for model in TRUTH_MODELS:
            rows = _rows(models, design=name, curve=model)
            if rows.empty or not c0:
                continue
            keep = rows["strain"].to_numpy(float) <= strain[-1] + 1e-9
            ax_c.plot(_pct(rows["strain"][keep]), rows["capacitance_pf"][keep] / c0,
                      color=_COLORS.get(model, "0.3"), linestyle="--", label=model)  # fmt: skip
        top = float(np.max(curve["c_over_c0"]))
        ax_c.set_ylim(0.9, 1.25 * top)  # a model near its pole (Eq 4) leaves the plot
        ax_c.set_title(f"{name}: C/C0", fontsize=10)
        ax_c.set_xlabel(_STRAIN_LABEL)
        ax_c.set_ylabel("C/C0 [-]")
        ax_c.grid(alpha=0.3)
        ax_c.legend(fontsize=7, loc="upper left")
        stretched = strain > 0  # the ratios are 0/0 at rest
        for direction, color in (("nu_w", "tab:blue"), ("nu_t", "tab:red")):
            label = _NU[direction[-1]]
            ax_nu.plot(_pct(strain), _measured_nu(d, direction[-1], strain), color=color,
                       linewidth=2, label=f"{label} measured (fit)")  # fmt: skip
            for kind, style, text in (("mean", "--", "section mean"), ("edge", ":", "free edge")):
                values = np.asarray(curve[f"{direction}_{kind}"], dtype=float)
                ax_nu.plot(_pct(strain[stretched]), values[stretched], color=color,
                           linestyle=style, label=f"{label} FE {text}")  # fmt: skip
        ax_nu.set_title(f"{name}: Hencky Poisson's ratios", fontsize=10)
        ax_nu.set_xlabel(_STRAIN_LABEL)
        ax_nu.set_ylabel(r"$\nu$ [-]")
        ax_nu.grid(alpha=0.3)
        ax_nu.legend(fontsize=7, loc="best")
    if not solved:  # drawn on request only (the report skips it: ``applies``)
        for ax in axes[0]:
            ax.text(0.5, 0.5, "truth/physics.json\nnot in this campaign", transform=ax.transAxes,
                    ha="center", va="center", fontsize=10, color="0.3")  # fmt: skip
            ax.set_xticks([])
            ax.set_yticks([])
    return fig


register_figure(
    "figure_truth",
    figure_truth,
    tables=("models",),
    designs=None,
    shows_nu=True,  # the measured ν beside the solve's: the caption counts the samples
    recreates=False,
    applies=has_truth,
    caption=(
        "The physical lab's truth (not a figure of the paper): for each design with a "
        "finite-element solve (truth/physics.json), C/C0 of every model (dashed) against the "
        "solved sensor's (black) up to the design's largest strain, and the Hencky ν_w and ν_t "
        "measured from the frames (the analysis' linear fits, solid) against the solve's "
        "section means (dashed) and free-edge values (dotted), all of the same stretches "
        "against the nominal strain: the cameras see the free edge, "
        "the capacitance follows the section mean (docs/physical-truth.md)."
    ),
)
