r"""The virtual lab's physics: the designs, the true state of a sample, its instruments.

What the virtual lab takes from the paper is imported from :mod:`stretchcap.paper`; what it
chooses for itself (its ratio shifts between designs, its scatter, noise, clocks, electrode
resistance and cameras) is defined here, since it describes the simulated lab and not the
paper (the list is in :mod:`stretchcap.virtual_lab`).

Kinematics
----------
The lower grip is fixed and the upper one moves. For an extension x the gauge strain and
the nominal strain are

.. math::
    \varepsilon_g = \frac{x}{L_g + 2 k L_{tr}}, \qquad
    \varepsilon = \frac{x}{L_0}, \quad L_0 = L_g + 2 L_{tr}                \qquad (S1)

with k = 0.5 the transition factor and L_g, L_tr the precycled gauge and transition
lengths. A material point at height Z above the lower end of the gauge sits at
:math:`L_{tr}(1 + k\varepsilon_g) + Z(1 + \varepsilon_g)` above the lower tab; the camera is
fixed and looks at the gauge's centre at rest.

The true active capacitance is the sum of parallel plates (Eq 1) of the gauge at
:math:`\varepsilon_g` and the two transitions at :math:`k\varepsilon_g`
(:func:`active_capacitance`). The meter sees the series circuit of the stationary tabs
plus active area (:math:`C_s`) with the electrodes' resistance, displayed as Cp-D:

.. math::
    D = \tan\delta + \omega R_s C_s, \qquad C_p = \frac{C_s}{1 + D^2}       \qquad (S2)

so the raw Cp sags where R_s grows, above ≈ 100 % strain.

"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, TypedDict, cast, overload

import numpy as np
import numpy.typing as npt

from stretchcap import paper
from stretchcap.geometry import SensorGeometry, parallel_plate
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve, lateral_stretch

__all__ = [
    "Design",
    "DESIGNS",
    "TRANSITION_STRAIN_FACTOR",
    "ELECTRODE",
    "VIEWS",
    "paper_ratios",
    "campaign_eps_r",
    "gauge_strain",
    "active_capacitance",
    "cp_d_reading",
    "Ratio",
    "View",
    "Sample",
    "Pull",
    "draw_sample",
    "offset_ratio",
    "thickness_profile",
    "true_state",
    "host_time",
    "tensile_time",
    "tensile_log",
    "lcr_times",
    "lcr_log",
    "frame_tensile_times",
]

Ratio = Callable[[Any], Any]

TRANSITION_STRAIN_FACTOR = paper.TRANSITION_FACTOR
"""Strain of the transition areas as a share of the gauge strain (paper, Figure 3 text)."""

STANDARD_C0 = paper.STANDARD_C0
"""Active capacitance of the standard sensor at rest [F] (paper: C0 ≈ 50 pF)."""

SENSOR_SECANT_MODULUS = paper.SENSOR_SECANT_MODULUS
"""Secant modulus of the sensor over 10 % strain [Pa] (paper: ≈ 0.3 MPa)."""

ELECTRODE_NU = paper.ELECTRODE_NU
"""Hencky Poisson's ratio of the EIG–silicone electrodes (paper, Figure 1d: ≈ 0.25)."""

ELECTRODE = MappingProxyType(
    {
        "sheet_resistance": 220.0,
        "strain_exponent": 3.5,
        "tan_delta": 0.002,
        "frequency": paper.LCR_FREQUENCY,
    }
)
"""Electrodes and meter (ours, except the paper's 400 Hz): R_□ [Ω/sq], a [-], tan δ [-], f [Hz]."""


class View(TypedDict):
    """A camera view: scale [px/mm], (width, height) [px], largest off-centre shift [mm]."""

    px_per_mm: float
    size: tuple[int, int]
    offset_mm: float


VIEWS: Mapping[str, View] = MappingProxyType(
    {
        "width": {"px_per_mm": 10.0, "size": (320, 560), "offset_mm": 1.5},
        "thickness": {"px_per_mm": 60.0, "size": (240, 480), "offset_mm": 0.3},
    }
)
"""Camera views (ours): scale [px/mm], (width, height) [px], largest off-centre shift [mm]."""

TENSILE_RATE = 50.0  # Bluehill sampling [Hz]
LCR_INTERVAL = 0.05  # host polling period [s]
FRAME_STEP = paper.FRAME_STEP  # nominal strain between frames [-]
MAX_STRAIN = paper.MAX_STRAIN  # nominal strain at the end of the pull [-]
HOLD = 2.0  # hold before and after the pull [s]


@dataclass(frozen=True)
class Design:
    """A sensor design of the campaign (lengths [m], speed [m/s]).

    Parameters
    ----------
    name : str
    length, width, thickness : float
        Gauge length, electrode width and dielectric thickness as cut [m].
    speed : float
        Crosshead speed of the test [m/s].
    measure_poisson : bool
        False for a prediction-only design (capacitance only, no frames).
    n_samples : int
        Samples in the paper's campaign.
    electrode_thickness, tab_length, transition_length : float, optional
        Each electrode layer, the tab and the transition at each end [m]; the defaults of
        :class:`SensorGeometry` when None (a design of a manifest states its own).
    eps_r : float, optional
        The design's relative permittivity [-]; the campaign's when None.
    """

    name: str
    length: float
    width: float
    thickness: float
    speed: float = paper.SPEED
    measure_poisson: bool = True
    n_samples: int = 6
    electrode_thickness: float | None = None
    tab_length: float | None = None
    transition_length: float | None = None
    eps_r: float | None = None

    def geometry(self, eps_r: float) -> SensorGeometry:
        """The design's nominal :class:`SensorGeometry` (ours: 15 mm tabs, 5 mm transitions)."""
        given = {
            k: getattr(self, k)
            for k in ("electrode_thickness", "tab_length", "transition_length")
            if getattr(self, k) is not None
        }
        return SensorGeometry(self.length, self.width, self.thickness, eps_r, **given)


_L, _W, _T = paper.STANDARD_LENGTH, paper.STANDARD_WIDTH, paper.STANDARD_THICKNESS

DESIGNS: Mapping[str, Design] = MappingProxyType(
    {
        d.name: d
        for d in (
            Design("standard", _L, _W, _T),
            Design("half-length", _L / 2, _W, _T, speed=paper.HALF_LENGTH_SPEED),
            Design("half-width", _L, _W / 2, _T),
            Design("double-thickness", _L, _W, paper.DOUBLE_THICKNESS),
            Design(
                "half-thickness", _L, _W, paper.HALF_THICKNESS, measure_poisson=False, n_samples=4
            ),
            Design(
                "quarter-length-half-width",
                _L / 4,
                _W / 2,
                _T,
                measure_poisson=False,
                n_samples=4,
            ),
        )
    }
)
"""The paper's designs (DESIGN.md), by name."""

_RATIO_SHIFT = {"double-thickness": (0.02, -0.02), "half-thickness": (-0.015, 0.015)}  # ours


def paper_ratios(design: str) -> tuple[PoissonCurve, PoissonCurve]:
    """True Hencky (ν_w, ν_t) of a design: the paper's Figure 1d/e trends.

    The 0.6 mm designs follow the standard sensor's 0.30 → 0.39 and 0.62 → 0.56 lines;
    double thickness is shifted by (+0.02, −0.02) and half thickness by (−0.015, +0.015)
    (our reading of "slightly higher ν_w, lower ν_t" and its opposite).
    """
    dw, dt = _RATIO_SHIFT.get(design, (0.0, 0.0))
    return offset_ratio(PAPER_NU_W, dw), offset_ratio(PAPER_NU_T, dt)


def campaign_eps_r() -> float:
    """Relative permittivity that gives the standard design C0 = 50 pF (Eq 1 solved for ε_r)."""
    g = DESIGNS["standard"].geometry(1.0)
    return SensorGeometry.eps_r_for(STANDARD_C0, g.stretchable_length, g.width, g.thickness)


# ---------------------------------------------------------------------------------------------
# physics of one sample


def gauge_strain(
    extension: Any, geometry: SensorGeometry, k: float = TRANSITION_STRAIN_FACTOR
) -> Any:
    """Gauge strain for a grip extension, Eq S1: ε_g = x / (L_g + 2 k L_tr).

    Parameters
    ----------
    extension : numeric
        Grip displacement from L0 [m].
    geometry : SensorGeometry
        The sample's precycled geometry.
    k : float
        Transition strain as a share of the gauge strain [-].
    """
    return np.asarray(extension) / (geometry.length + 2.0 * k * geometry.transition_length)


def active_capacitance(
    geometry: SensorGeometry,
    nu_w: Ratio,
    nu_t: Ratio,
    gauge_strain: Any,
    k: float = TRANSITION_STRAIN_FACTOR,
) -> np.ndarray:
    """True capacitance of the stretchable area: gauge plus both transitions (Eq 1 each).

    Each segment of rest length L_i at strain ε_i is a parallel plate of length
    L_i(1 + ε_i), width w·λ_w(ε_i) and thickness t·λ_t(ε_i), λ = (1 + ε)^(−ν(ε)) (Eq 3);
    the gauge is at ε_g, the transitions at k·ε_g.

    Parameters
    ----------
    geometry : SensorGeometry
        The sample at rest after precycling.
    nu_w, nu_t : callable
        Hencky ratios as functions of strain [-].
    gauge_strain : array_like
        Gauge strain [-].
    k : float
        Transition factor [-].

    Returns
    -------
    ndarray
        Capacitance [F].
    """
    eg = np.asarray(gauge_strain, dtype=float)

    def plate(length: float, strain: np.ndarray) -> np.ndarray:
        c = parallel_plate(
            geometry.eps_r,
            length * (1.0 + strain),
            geometry.width * lateral_stretch(nu_w(strain), strain),
            geometry.thickness * lateral_stretch(nu_t(strain), strain),
        )
        return np.asarray(c)

    return plate(geometry.length, eg) + 2.0 * plate(geometry.transition_length, k * eg)


def cp_d_reading(c_series: Any, r_series: Any, tan_delta: float, frequency: float) -> tuple:
    """What a Cp-D meter shows for a lossy capacitor in series with a resistance, Eq S2.

    Parameters
    ----------
    c_series : array_like
        Series capacitance [F].
    r_series : array_like
        Series resistance [Ω].
    tan_delta : float
        Loss tangent of the dielectric [-].
    frequency : float
        Test frequency [Hz].

    Returns
    -------
    (ndarray, ndarray)
        Cp [F] and D [-].
    """
    cs = np.asarray(c_series, dtype=float)
    d = tan_delta + 2.0 * np.pi * frequency * np.asarray(r_series) * cs
    return cs / (1.0 + d**2), d


def _neo_hookean_mu(secant_modulus: float, strain: float = 0.1) -> float:
    """Shear modulus μ of an incompressible neo-Hookean solid with a given secant modulus [Pa]."""
    lam = 1.0 + strain
    return secant_modulus * strain / (lam - lam**-2)


@dataclass(frozen=True)
class Sample:
    """Everything drawn for one virtual sample (SI units)."""

    id: str
    design: str
    view: str | None
    geometry: SensorGeometry
    nu_w_offset: float
    nu_t_offset: float
    precycle_set: float
    clock_offset: float
    clock_drift: float
    sheet_resistance: float
    shear_modulus: float
    tilt: float
    offset: float
    light: tuple[float, float, float]
    thickness_waves: tuple[tuple[float, float, float], ...]
    frame_scale: float
    lab_seed: int
    base_ratios: tuple[Ratio, Ratio] = field(repr=False)
    spec: Design | None = field(default=None, repr=False)

    def ratios(self) -> tuple[Ratio, Ratio]:
        """The sample's true (ν_w, ν_t): the design's curves shifted by its own offsets."""
        nu_w, nu_t = self.base_ratios
        return offset_ratio(nu_w, self.nu_w_offset), offset_ratio(nu_t, self.nu_t_offset)

    @property
    def design_spec(self) -> Design:
        """The sample's design: the one it was drawn from, else the paper's of its name."""
        return self.spec if self.spec is not None else DESIGNS[self.design]

    @property
    def speed(self) -> float:
        """Crosshead speed of the design's test [m/s]."""
        return self.design_spec.speed


@overload
def offset_ratio(ratio: PoissonCurve, delta: float) -> PoissonCurve: ...
@overload
def offset_ratio(ratio: Ratio, delta: float) -> Ratio: ...
def offset_ratio(ratio: Ratio, delta: float) -> Ratio:
    """A ratio ν(ε) shifted by ``delta`` [-]; a :class:`PoissonCurve` stays one."""
    if isinstance(ratio, PoissonCurve):
        return ratio.with_coefficients((ratio.coefficients[0] + delta, *ratio.coefficients[1:]))
    return lambda strain: np.asarray(ratio(strain)) + delta


def draw_sample(
    design: Design,
    number: int,
    view: str | None,
    ratios: tuple[Ratio, Ratio],
    eps_r: float,
    seed: int,
    design_index: int,
    frame_scale: float,
) -> Sample:
    """Draw one sample of a design: its precycled geometry, offsets, clocks, light, seed.

    Parameters
    ----------
    design : Design
    number : int
        The sample's number within its design (1, 2, ...).
    view : {"width", "thickness"} or None
        The camera view; None for a sample without frames.
    ratios : (callable, callable)
        The design's true Hencky (ν_w, ν_t) as functions of strain [-].
    eps_r : float
        Relative permittivity of the dielectric [-].
    seed, design_index : int
        The campaign's seed and the design's place in :data:`DESIGNS`: with ``number`` they
        seed the sample's own generator, so its draws do not depend on the other samples.
    frame_scale : float
        Scale of the frames against :data:`VIEWS` [-].
    """
    rng = np.random.default_rng([seed, design_index, number])
    nominal = design.geometry(eps_r)
    precycle_set = rng.uniform(0.01, 0.03)
    l0 = nominal.stretchable_length * (1.0 + precycle_set) + rng.normal(0.0, 1e-3)
    scale = l0 / nominal.stretchable_length
    geometry = SensorGeometry(
        length=nominal.length * scale,
        width=nominal.width * (1.0 + rng.normal(0.0, 0.01)),
        thickness=nominal.thickness * (1.0 + rng.normal(0.0, 0.03)),
        eps_r=eps_r,
        tab_length=nominal.tab_length,
        transition_length=nominal.transition_length * scale,
        electrode_thickness=nominal.electrode_thickness,
    )
    waves = tuple(
        (amp, rng.uniform(*period), rng.uniform(0.0, 2.0 * np.pi))
        for amp, period in ((0.02, (0.03, 0.06)), (0.01, (0.003, 0.008)))
    )
    largest_offset = VIEWS[view]["offset_mm"] if view else 0.0  # [mm]
    return Sample(
        id=f"{design.name}-{number}",
        design=design.name,
        view=view,
        geometry=geometry,
        nu_w_offset=rng.normal(0.0, 0.01),
        nu_t_offset=rng.normal(0.0, 0.01),
        precycle_set=precycle_set,
        clock_offset=rng.uniform(3.0, 15.0),
        clock_drift=rng.uniform(-20e-6, 20e-6),
        sheet_resistance=ELECTRODE["sheet_resistance"] * (1.0 + rng.normal(0.0, 0.1)),
        shear_modulus=_neo_hookean_mu(SENSOR_SECANT_MODULUS) * (1.0 + rng.normal(0.0, 0.05)),
        tilt=np.deg2rad(rng.uniform(-1.0, 1.0)),
        offset=rng.uniform(-1.0, 1.0) * largest_offset * 1e-3,
        light=(rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(0.05, 0.15)),
        thickness_waves=waves,
        frame_scale=frame_scale,
        lab_seed=int(rng.integers(2**63)),
        base_ratios=ratios,
        spec=design,
    )


def thickness_profile(sample: Sample, z: np.ndarray) -> np.ndarray:
    """Local dielectric thickness / sample thickness at material height z [m] above the gauge's end.

    Normalised so that the capacitance-equivalent thickness at rest, 1 / mean(1/t) over the
    stretchable length, is the sample's thickness.
    """

    def raw(zz: np.ndarray) -> np.ndarray:
        waves = sum(a * np.sin(2.0 * np.pi * zz / p + ph) for a, p, ph in sample.thickness_waves)
        return 1.0 + cast(np.ndarray, waves)

    g = sample.geometry
    grid = np.linspace(-g.transition_length, g.length + g.transition_length, 4001)
    return raw(z) * np.mean(1.0 / raw(grid))


# ---------------------------------------------------------------------------------------------
# the pull: motion, clocks, instruments


@dataclass(frozen=True)
class Pull:
    """The programmed pull: hold, constant speed to MAX_STRAIN·L0, hold.

    Parameters
    ----------
    l0 : float
        Stretchable length after precycling [m].
    speed : float
        Crosshead speed [m/s].
    """

    l0: float
    speed: float

    @property
    def pull_time(self) -> float:
        """Duration of the constant-speed part [s]."""
        return MAX_STRAIN * self.l0 / self.speed

    @property
    def duration(self) -> float:
        """Duration of the whole test, both holds included [s]."""
        return 2.0 * HOLD + self.pull_time

    def extension(self, t: npt.ArrayLike) -> np.ndarray:
        """Grip extension [m] at tensile-clock times ``t`` [s]."""
        return self.speed * np.clip(np.asarray(t) - HOLD, 0.0, self.pull_time)


def true_state(sample: Sample, pull: Pull, t_tensile: np.ndarray) -> dict[str, np.ndarray]:
    """The true state of a sample at tensile-clock times [SI]."""
    g = sample.geometry
    nu_w, nu_t = sample.ratios()
    x = pull.extension(t_tensile)
    eg = gauge_strain(x, g)
    c_active = active_capacitance(g, nu_w, nu_t, eg)
    return {
        "tensile_time_s": t_tensile,
        "extension": x,
        "nominal_strain": x / g.stretchable_length,
        "gauge_strain": eg,
        "width": g.width * lateral_stretch(nu_w(eg), eg),
        "thickness": g.thickness * lateral_stretch(nu_t(eg), eg),
        "electrode_thickness": g.electrode_thickness * lateral_stretch(ELECTRODE_NU, eg),
        "nu_w": np.asarray(nu_w(eg), dtype=float),
        "nu_t": np.asarray(nu_t(eg), dtype=float),
        "capacitance": c_active,
        "series_resistance": _series_resistance(sample, eg),
    }


def host_time(sample: Sample, t_tensile: npt.ArrayLike) -> np.ndarray:
    """Host-clock time [s] of tensile-clock times ``t_tensile`` [s] (offset and drift)."""
    return sample.clock_offset + np.asarray(t_tensile) * (1.0 + sample.clock_drift)


def tensile_time(sample: Sample, t_host: npt.ArrayLike) -> np.ndarray:
    """Tensile-clock time [s] of host-clock times ``t_host`` [s]; inverse of :func:`host_time`."""
    return (np.asarray(t_host) - sample.clock_offset) / (1.0 + sample.clock_drift)


def tensile_log(sample: Sample, pull: Pull, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Bluehill channels: time [s], extension [m], load [N]."""
    g = sample.geometry
    t = np.arange(int(np.floor(pull.duration * TENSILE_RATE)) + 1) / TENSILE_RATE
    x = pull.extension(t)
    lam = 1.0 + gauge_strain(x, g)
    area = g.width * (g.thickness + 2.0 * g.electrode_thickness)
    load = sample.shear_modulus * (lam - lam**-2) * area
    return {
        "time": t,
        "extension": x + rng.normal(0.0, 1e-6, t.size),
        "load": load + rng.normal(0.0, 0.01) + rng.normal(0.0, 3e-3, t.size),
    }


def lcr_times(sample: Sample, pull: Pull, rng: np.random.Generator) -> np.ndarray:
    """Host times of the meter's readings: from just after the script starts to after the pull."""
    end = host_time(sample, pull.duration) + rng.uniform(1.0, 3.0)
    n = int(np.ceil(end / LCR_INTERVAL)) + 1
    t = rng.uniform(0.1, 0.4) + np.cumsum(LCR_INTERVAL + rng.uniform(0.0, 4e-3, n))
    return t[t <= end]


def lcr_log(sample: Sample, state: Mapping[str, np.ndarray], rng: np.random.Generator) -> dict:
    """E4980A Cp-D readings of the true state, Eq S2, with noise."""
    cs = state["capacitance"] + sample.geometry.tab_capacitance
    cp, d = cp_d_reading(
        cs, state["series_resistance"], ELECTRODE["tan_delta"], ELECTRODE["frequency"]
    )
    n = cp.size
    cp = cp + rng.normal(0.0, 1.0, n) * np.hypot(0.02e-12, 5e-4 * cp)
    d = d + rng.normal(0.0, 1.0, n) * np.hypot(5e-5, 5e-3 * d)
    return {"cp": cp, "d": d}


def _series_resistance(sample: Sample, gauge_strain: np.ndarray) -> np.ndarray:
    """Electrodes' series resistance, R_s = R_□ (L0 / w0) exp(a ε_g) [Ω] (ours)."""
    g = sample.geometry
    squares = g.stretchable_length / g.width
    return sample.sheet_resistance * squares * np.exp(ELECTRODE["strain_exponent"] * gauge_strain)


def frame_tensile_times(pull: Pull, rng: np.random.Generator) -> np.ndarray:
    """Tensile-clock times of the host-triggered frames, every FRAME_STEP of nominal strain."""
    k = np.arange(int(round(MAX_STRAIN / FRAME_STEP)) + 1)
    t = HOLD + k * FRAME_STEP * pull.l0 / pull.speed + rng.normal(0.0, 5e-3, k.size)
    return np.clip(t, HOLD, HOLD + pull.pull_time)
