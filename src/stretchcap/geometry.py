"""Sensor geometry and the parallel-plate capacitance (Eq 1 of the paper).

A sensor (Figure 1b of the paper) has a gauge area of uniform strain, a transition area at
each end between the gauge and the tab, and a stationary tab at each end where the copper
strips are glued. The electrodes overlap over all three, so the LCR meter sees the tabs'
capacitance too; the paper subtracts it ("Experimental Section").

Our own choices, where the paper's Supporting Information (Table S1) is not available:
tabs 15 mm long and as wide as the gauge, transitions 5 mm long at each end and as wide as
the gauge, electrodes 0.2 mm thick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import Numeric, as_float_array, check_positive, like
from stretchcap.errors import StretchcapError

__all__ = [
    "EPSILON_0",
    "parallel_plate",
    "palmer_fringe_factor",
    "SensorGeometry",
    "tab_fraction",
    "subtract_tab_capacitance",
]

EPSILON_0: float = 8.8541878188e-12
"""Vacuum permittivity [F/m]: the CODATA 2022 recommended value 8.8541878188(14)e-12 F/m
(NIST, https://physics.nist.gov/constants), equal to ``scipy.constants.epsilon_0`` to the
last digit (tested); written out so that importing the geometry does not load SciPy."""


@overload
def parallel_plate(eps_r: float, length: float, width: float, thickness: float) -> float: ...
@overload
def parallel_plate(
    eps_r: ArrayLike, length: ArrayLike, width: ArrayLike, thickness: ArrayLike
) -> Numeric: ...
def parallel_plate(
    eps_r: ArrayLike, length: ArrayLike, width: ArrayLike, thickness: ArrayLike
) -> Numeric:
    r"""Ideal parallel-plate capacitance, Eq 1 of the paper.

    .. math:: C = \epsilon_0 \epsilon_r \frac{L w}{t}   \qquad (1)

    Parameters
    ----------
    eps_r : numeric
        Relative permittivity of the dielectric [-].
    length, width : numeric
        Length and width of the electrodes' overlap [m].
    thickness : numeric
        Dielectric thickness [m].

    Returns
    -------
    numeric
        Capacitance [F], of the kind of ``length``.
    """
    arrays = {
        n: as_float_array(v, n)
        for n, v in (
            ("eps_r", eps_r),
            ("length", length),
            ("width", width),
            ("thickness", thickness),
        )
    }
    for name, arr in arrays.items():
        if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
            raise StretchcapError(f"{name} = {np.ravel(arr)[0]!r}... must be positive and finite")
    c = EPSILON_0 * arrays["eps_r"] * arrays["length"] * arrays["width"] / arrays["thickness"]
    return like(c, length)


def palmer_fringe_factor(length: float, width: float, thickness: float) -> float:
    r"""Palmer's fringe-field factor of a rectangular parallel-plate capacitor.

    .. math::
        \frac{C}{C_{\mathrm{ideal}}} = \left[1 + \frac{t}{\pi L}\left(1 + \ln\frac{2\pi L}{t}\right)\right]
                                       \left[1 + \frac{t}{\pi w}\left(1 + \ln\frac{2\pi w}{t}\right)\right]

    H. B. Palmer, "The capacitance of a parallel-plate capacitor by the Schwartz-Christoffel
    transformation", Trans. AIEE 56 (1937) 363-366, doi:10.1109/T-AIEE.1937.5057547.

    Notes
    -----
    Palmer's result is for plates in one homogeneous medium. In a sensor the fringe field
    runs partly through air (ε_r = 1) outside the dielectric, so the true correction is
    smaller; treat this factor as an upper bound. For the standard sensor (100 × 10 mm,
    t = 0.6 mm) it is 1.12 (about +12 %, mostly from the width edges), and for a 5 mm wide
    sensor 1.20. The factor changes with strain as t/w changes, which is why it is offered as
    an option of the models and not folded into C0.

    Parameters
    ----------
    length, width, thickness : float
        Overlap length, width and dielectric thickness [m].
    """
    length = check_positive(length, "length")
    width = check_positive(width, "width")
    thickness = check_positive(thickness, "thickness")

    def side(a: float) -> float:
        return float(1.0 + thickness / (np.pi * a) * (1.0 + np.log(2.0 * np.pi * a / thickness)))

    return float(side(length) * side(width))


@dataclass(frozen=True)
class SensorGeometry:
    """Geometry of a parallel-plate strain sensor at rest (all lengths [m]).

    Parameters
    ----------
    length : float
        Gauge length: the part of uniform strain [m].
    width : float
        Electrode (active) width [m].
    thickness : float
        Dielectric thickness [m].
    eps_r : float
        Relative permittivity of the dielectric [-].
    tab_length : float
        Length of the stationary tab at each end [m] (ours: 15 mm).
    transition_length : float
        Length of the transition at each end between tab and gauge [m] (ours: 5 mm).
    electrode_thickness : float
        Thickness of each electrode layer [m] (paper: about 0.2 mm).
    tab_width : float, optional
        Width of the tabs' electrode overlap [m]; the gauge width when omitted.
    """

    length: float
    width: float
    thickness: float
    eps_r: float
    tab_length: float = paper.TAB_LENGTH
    transition_length: float = paper.TRANSITION_LENGTH
    electrode_thickness: float = paper.ELECTRODE_THICKNESS
    tab_width: float | None = None

    def __post_init__(self) -> None:
        for name in ("length", "width", "thickness", "eps_r"):
            check_positive(getattr(self, name), name)
        for name in ("tab_length", "transition_length", "electrode_thickness"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise StretchcapError(f"{name} = {v!r} must be a non-negative finite number")
        if self.tab_width is not None:
            check_positive(self.tab_width, "tab_width")

    @classmethod
    def from_mm(
        cls,
        length_mm: float,
        width_mm: float,
        thickness_mm: float,
        eps_r: float,
        tab_length_mm: float = paper.TAB_LENGTH * 1e3,
        transition_length_mm: float = paper.TRANSITION_LENGTH * 1e3,
        electrode_thickness_mm: float = paper.ELECTRODE_THICKNESS * 1e3,
    ) -> SensorGeometry:
        """Build from millimetres, the field's unit."""
        return cls(
            length_mm * 1e-3,
            width_mm * 1e-3,
            thickness_mm * 1e-3,
            eps_r,
            tab_length_mm * 1e-3,
            transition_length_mm * 1e-3,
            electrode_thickness_mm * 1e-3,
        )

    @property
    def stretchable_length(self) -> float:
        """Gauge plus both transitions [m]: the length that stretches."""
        return self.length + 2.0 * self.transition_length

    @property
    def transition_fraction(self) -> float:
        """Share of the stretchable length taken by the two transitions [-]."""
        return 2.0 * self.transition_length / self.stretchable_length

    @property
    def active_area(self) -> float:
        """Electrode overlap that stretches (gauge and transitions) [m^2]."""
        return self.stretchable_length * self.width

    @property
    def tab_area(self) -> float:
        """Electrode overlap of both stationary tabs [m^2]."""
        return 2.0 * self.tab_length * (self.tab_width or self.width)

    @property
    def c0(self) -> float:
        """Capacitance of the stretchable (active) area at rest, Eq 1 [F]."""
        return float(
            parallel_plate(self.eps_r, self.stretchable_length, self.width, self.thickness)
        )

    @property
    def tab_capacitance(self) -> float:
        """Capacitance of both stationary tabs, Eq 1 [F]."""
        if self.tab_area == 0:
            return 0.0
        return EPSILON_0 * self.eps_r * self.tab_area / self.thickness

    def c0_with_fringe(self) -> float:
        """Active capacitance at rest with Palmer's fringe factor [F] (an upper bound)."""
        return self.c0 * palmer_fringe_factor(self.stretchable_length, self.width, self.thickness)

    @staticmethod
    def eps_r_for(c0: float, length: float, width: float, thickness: float) -> float:
        """Relative permittivity that gives an active capacitance ``c0`` [F] (Eq 1 solved for ε_r)."""
        check_positive(c0, "c0")
        return c0 * thickness / (EPSILON_0 * length * width)


def tab_fraction(tab_area: float, active_area: float) -> float:
    """Share of the total electrode overlap that lies in the stationary tabs [-]."""
    if not (np.isfinite(tab_area) and tab_area >= 0):
        raise StretchcapError(f"tab_area = {tab_area!r} must be non-negative")
    check_positive(active_area, "active_area")
    return tab_area / (tab_area + active_area)


def subtract_tab_capacitance(
    c_total: ArrayLike, tab_area: float, active_area: float, c_total_at_rest: float | None = None
) -> Numeric:
    """Capacitance of the stretchable area: the measured total minus the stationary tabs.

    The paper (Experimental Section) subtracts the tabs' capacitance, found from the measured
    capacitance at rest and the tabs' share of the electrode area:

    .. math:: C_{active}(\\varepsilon) = C_{total}(\\varepsilon) - C_{total}(0) \\frac{A_{tab}}{A_{tab} + A_{active}}

    Parameters
    ----------
    c_total : numeric
        Measured capacitance [F].
    tab_area, active_area : float
        Electrode overlap of the tabs and of the stretchable area at rest [m^2].
    c_total_at_rest : float, optional
        Measured capacitance at zero strain [F]; the first value of ``c_total`` when omitted
        (which then must be a series recorded from rest).
    """
    c = as_float_array(c_total, "c_total")
    if c_total_at_rest is None and c.ndim == 0:
        raise StretchcapError("c_total_at_rest: needed when c_total is a single value")
    rest = float(np.ravel(c)[0]) if c_total_at_rest is None else float(c_total_at_rest)
    check_positive(rest, "c_total_at_rest")
    return like(c - rest * tab_fraction(tab_area, active_area), c_total)
