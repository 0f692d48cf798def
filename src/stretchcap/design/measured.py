r"""Measured Poisson's ratios as the stack of a design: one built design's curves and draws.

A designer who has built and measured a sensor (``stretchcap analyze``) can design from its
measured Hencky :math:`\nu_w(\varepsilon)`, :math:`\nu_t(\varepsilon)` instead of the
laminate model. :class:`MeasuredRatios` holds them in memory (SI); the command line reads
them from an analysis' ``results.json`` and its ``model-<design>.json``.

What they can stand for
-----------------------
- **Only the thicknesses they were measured at.** The ratios depend on the stack through its
  thicknesses (the paper's double-thickness sensor: higher ν_w, lower ν_t), so
  :func:`stretchcap.design.design` refuses a dielectric or electrode thickness other than
  the measured design's (within :data:`stretchcap.paper.DESIGN_THICKNESS_RTOL`); the
  laminate model (a stack) is the source for other thicknesses. In-plane size does not
  change them: every length and width is allowed.
- **C0 from the measured one.** Unless ε_r is given, the candidates' permittivity is the
  measured design's effective one, :math:`\epsilon_r = C_0 t / (\epsilon_0 (L + 2L_t) w F)`
  from its measured C0 at its geometry (:meth:`MeasuredRatios.eps_r`, with Palmer's factor
  F where the requirements use it), so that a candidate of the measured geometry is
  predicted at the measured C0.
- **Bands from the bootstrap draws.** Each draw of the analysis' bootstrap (samples resampled
  with replacement, ν and C0 refitted on each) is carried through a candidate's prediction;
  the band of C0, GF, ΔC per strain, the strain-reading error and C(ε) is the
  (1 ∓ level)/2 percentiles over the draws (:data:`stretchcap.paper.DESIGN_BAND_LEVEL`,
  the level of analyze's bands). A C0 band only where ε_r comes from the measurement.
  Without draws (one sample) there is no band, and :attr:`MeasuredRatios.notes` says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.geometry import EPSILON_0, palmer_fringe_factor
from stretchcap.poisson import PoissonCurve

__all__ = ["MeasuredRatios", "RatioDraw"]


@dataclass(frozen=True)
class RatioDraw:
    """One bootstrap draw of the measured design: its refitted ν curves and C0 [F] (or None)."""

    nu_w: PoissonCurve
    nu_t: PoissonCurve
    c0: float | None = None


@dataclass(frozen=True)
class MeasuredRatios:
    """A measured design's Poisson's ratios, geometry and bootstrap draws (SI).

    Attributes
    ----------
    design : str
        The measured design's name.
    nu_w, nu_t : PoissonCurve
        Its fitted Hencky ratios [-].
    thickness, electrode_thickness : float
        The thicknesses it was measured at [m]; the only ones the ratios stand for.
    length, width, transition_length : float
        Its gauge length, width and transition length at each end [m].
    c0 : float
        Its measured active capacitance at rest [F].
    max_strain : float
        The largest strain its samples reached [-]; beyond it the ratios are extrapolated.
    draws : tuple of RatioDraw
        The analysis' bootstrap draws (empty: no band).
    notes : tuple of str
        What the user should know about them (one sample, a direction from one sample, ...).
    """

    design: str
    nu_w: PoissonCurve
    nu_t: PoissonCurve
    thickness: float
    electrode_thickness: float
    length: float
    width: float
    transition_length: float
    c0: float
    max_strain: float
    draws: tuple[RatioDraw, ...] = ()
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("thickness", "electrode_thickness", "length", "width", "c0", "max_strain"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise StretchcapError(f"measured design {self.design!r}: {name} = {value!r}")
        object.__setattr__(self, "draws", tuple(self.draws))
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def pair(self) -> tuple[PoissonCurve, PoissonCurve]:
        """(ν_w, ν_t)."""
        return self.nu_w, self.nu_t

    @property
    def banded(self) -> bool:
        """Enough draws for a band (:data:`stretchcap.paper.DESIGN_MIN_BAND_DRAWS`)."""
        return len(self.draws) >= paper.DESIGN_MIN_BAND_DRAWS

    def eps_r(self, fringe: bool = True) -> float:
        """Effective ε_r that gives the measured C0 at the measured geometry [-]."""
        stretch = self.length + 2 * self.transition_length
        factor = palmer_fringe_factor(stretch, self.width, self.thickness) if fringe else 1.0
        return self.c0 * self.thickness / (EPSILON_0 * stretch * self.width * factor)

    def check_thickness(self, thickness: float, electrode_thickness: float) -> None:
        """Refuse thicknesses [m] other than the measured ones (the ratios depend on them)."""
        tol = paper.DESIGN_THICKNESS_RTOL
        if np.isclose(thickness, self.thickness, rtol=tol, atol=0) and np.isclose(
            electrode_thickness, self.electrode_thickness, rtol=tol, atol=0
        ):
            return
        raise StretchcapError(
            f"thickness {thickness * 1e3:g} mm, electrodes {electrode_thickness * 1e3:g} mm: "
            f"the ratios of design {self.design!r} were measured at "
            f"{self.thickness * 1e3:g} mm with {self.electrode_thickness * 1e3:g} mm electrodes "
            "and hold only there (they depend on the thicknesses); use a stack (the laminate "
            "model) for other thicknesses"
        )

    def draw_pairs(self) -> list[tuple[PoissonCurve, PoissonCurve]]:
        """(ν_w, ν_t) of every draw."""
        return [(d.nu_w, d.nu_t) for d in self.draws]

    def c0_scale(self) -> np.ndarray:
        """Each draw's C0 over the measured C0 (1 where a draw has none) [-]."""
        return np.array([1.0 if d.c0 is None else d.c0 / self.c0 for d in self.draws])
