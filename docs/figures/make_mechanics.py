"""Draw ``docs/figures/mechanics-paper-trend.png``: which laminate models reproduce the paper's
ν_w(ε) and ν_t(ε) of the standard sensor (docs/mechanics.md, issue 12 item 4).

Run from the repository root: ``python docs/figures/make_mechanics.py`` (≈ 10 s).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stretchcap import paper  # noqa: E402
from stretchcap.laminate import identify_electrode, solve, standard_stack  # noqa: E402
from stretchcap.materials import NeoHooke  # noqa: E402
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W  # noqa: E402

OUT = Path(__file__).resolve().parent / "mechanics-paper-trend.png"
EPS = np.linspace(0.05, 1.5, 12)  # the identification's strains [-]
PLOT = np.linspace(0.0, 1.5, 31)


def _identify(stack, params, dielectric_params=(), with_nu_t=True):
    fitted, _ = identify_electrode(
        EPS,
        PAPER_NU_W(EPS),
        stack,
        params,
        nu_t_measured=PAPER_NU_T(EPS) if with_nu_t else None,
        dielectric_params=dielectric_params,
        starts=paper.IDENTIFY_STARTS,
        seed=1,
    )
    return fitted


def models():
    """(label, stack, line style) of each model drawn."""
    base = standard_stack()
    incompressible = base.with_layer_material(1, NeoHooke(0.07e6))
    best = _identify(base, ("mu", "alpha", "poisson"), ("bulk",))
    return [
        ("default stack (hyperfoam α = 2, ν = 0.25)", base, ":"),
        (
            "hyperfoam (μ, α, ν) on ν_w only, dielectric ν = 0.47",
            _identify(base, ("mu", "alpha", "poisson"), with_nu_t=False),
            "-.",
        ),
        (
            "hyperfoam (μ, α, ν), incompressible dielectric",
            _identify(incompressible, ("mu", "alpha", "poisson")),
            (0, (5, 1)),
        ),
        ("hyperfoam (μ, α, ν) + dielectric κ on ν_w and ν_t", best, "-"),
        (
            "same, double thickness (prediction)",
            best.with_dielectric_thickness(paper.DOUBLE_THICKNESS),
            "--",
        ),
    ]


def main() -> None:
    drawn = [(name, solve(stack, PLOT), style) for name, stack, style in models()]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for ax, curve, key, label in (
        (axes[0], PAPER_NU_W, "nu_w", "ν_w (Hencky)"),
        (axes[1], PAPER_NU_T, "nu_t", "ν_t (Hencky)"),
    ):
        ax.plot(100 * PLOT, curve(PLOT), "k", lw=3, alpha=0.3, label="paper (standard)")
        ax.fill_between(100 * PLOT, curve(PLOT) - 0.02, curve(PLOT) + 0.02, color="k", alpha=0.07)
        for name, result, style in drawn:
            ax.plot(100 * PLOT, getattr(result, key), ls=style, label=name)
        ax.set(xlabel="strain [%]", ylabel=label)
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("Laminate models against the paper's ν_w(ε), ν_t(ε) (band: ±0.02)")
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)


if __name__ == "__main__":
    main()
