"""The design figure: sensitivity against linearity, one curve per electrode thickness.

:func:`plot_tradeoff` draws the numbers of :func:`stretchcap.design.tradeoff` (the gauge
factor and the linear readout's strain error of the standard length, per dielectric and
electrode thickness); the design package computes them and draws nothing. matplotlib is
imported inside.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_tradeoff"]


def plot_tradeoff(
    trade: Mapping[tuple[float, float], tuple[float, float]],
    strain_for_sensitivity: float,
    ax: Axes | None = None,
) -> Figure:
    """Gauge factor against the linear readout's strain error, per thickness pair.

    Parameters
    ----------
    trade : mapping
        (dielectric thickness, electrode thickness) [m] → (gauge factor [-], strain error
        of a linear readout [fraction of full scale]), as :func:`stretchcap.design.tradeoff`
        returns it.
    strain_for_sensitivity : float
        The working strain the gauge factor is taken at [-] (the axis label).
    ax : matplotlib.axes.Axes, optional
        Draw here; its figure is returned.

    Returns
    -------
    matplotlib.figure.Figure
        One line per electrode thickness, each point labelled with its dielectric
        thickness [mm].
    """
    if ax is None:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 3.8))
    else:
        fig = ax.get_figure(root=True)  # type: ignore[assignment]
    for te in sorted({e for _, e in trade}):
        pts = sorted((t, v) for (t, e), v in trade.items() if e == te)
        lin = [100 * v[1] for _, v in pts]
        gf = [v[0] for _, v in pts]
        ax.plot(lin, gf, "o-", label=f"electrodes {te * 1e3:g} mm")
        for (t, _), x, y in zip(pts, lin, gf, strict=True):
            ax.annotate(f"{t * 1e3:g}", (x, y), textcoords="offset points", xytext=(4, -9))
    ax.legend(title="labels: dielectric [mm]", fontsize=8)
    ax.set_xlabel("strain error of a linear readout [% of full scale]")
    ax.set_ylabel(f"gauge factor at ε = {strain_for_sensitivity:g}")
    ax.set_title("Sensitivity against linearity (laminate model)")
    fig.tight_layout()
    return fig
