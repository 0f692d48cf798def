r"""The virtual lab: a whole test campaign written as a real lab would leave it.

:func:`simulate_campaign` writes a campaign folder as ``docs/manifest.md`` specifies: an
``experiment.toml``, per sample an Instron Bluehill raw-data CSV (``tensile.csv``), a
host-timestamped Keysight E4980A Cp-D log (``lcr.csv``) and, for the designs whose
Poisson's ratios are measured, a folder of 8-bit PNG frames with their host times
(``frames/``, ``frame_times.csv``); and beside them ``truth/``: what really happened
(strains, dimensions, ratios, the active capacitance) at every frame and every LCR time,
and ``truth/campaign.json`` with every drawn parameter, including the clock offsets that
``experiment.toml`` leaves out so that :mod:`stretchcap.sync` must estimate them.

What is the paper's and what is ours
------------------------------------
The paper (``DESIGN.md``, "What the paper reports"):

- the designs: standard 100 × 10 mm, dielectric 0.60 mm; half-length 50 × 10 mm;
  half-width 100 × 5 mm; double thickness 100 × 10 mm, 1.10 mm; the prediction-only
  half-thickness (0.36 mm) and quarter-length-half-width (25 × 5 mm) designs; electrodes
  about 0.2 mm; n = 6 samples per measured design and 4 per prediction-only design;
- C0 of the standard sensor ≈ 50 pF (we choose ε_r so, from Eq 1 over the stretchable area);
- the test: stretch to ≈ 150 % at 5 mm/s (2.5 mm/s for the half-length design), LCR at
  400 Hz, a frame every ≈ 5 % strain, the length after precycling as L0;
- the transition areas strain ≈ 0.5 × the gauge strain (:data:`TRANSITION_STRAIN_FACTOR`);
- Hencky ν_w 0.30 → 0.39 and ν_t 0.62 → 0.56 over 0–150 %, linear (Figure 1d/e), and
  "double thickness: slightly higher ν_w, lower ν_t";
- secant modulus of the sensor over 10 % ≈ 0.3 MPa; EIG–silicone electrodes ν ≈ 0.25.

Ours (no source; chosen to make a plausible lab):

- tabs 15 mm and transitions 5 mm at each end (as in :mod:`stretchcap.geometry`);
- double thickness ν_w + 0.02, ν_t − 0.02; half-thickness ν_w − 0.015, ν_t + 0.015;
- scatter between samples (normal, standard deviations): width 1 %, thickness 3 %,
  L0 1 mm, precycling set uniform 1–3 % of the stretchable length, ν offsets 0.01, modulus
  5 %, electrode sheet resistance 10 %;
- load: incompressible neo-Hookean gauge, nominal stress :math:`P = \mu(\lambda - \lambda^{-2})`
  with μ from the paper's 0.3 MPa secant modulus, on the as-cut cross-section (dielectric
  plus both electrodes); load noise 3 mN, a zero offset of 10 mN; extension noise 1 µm;
- electrodes' series resistance :math:`R_s = R_\square (L_0 / w_0) e^{a \varepsilon_g}`
  with :math:`R_\square` = 220 Ω/sq and a = 3.5 (:data:`ELECTRODE`), dielectric loss
  tan δ = 0.002, meter noise 0.02 pF ⊕ 0.05 % on Cp and 5·10⁻⁵ ⊕ 0.5 % on D;
- clocks: the host's clock reads ``clock_offset_s`` (uniform 3–15 s) at tensile time 0 and
  runs fast or slow by up to ±20 ppm; LCR readings every 50 ms plus up to 4 ms of jitter;
  frames triggered by the host every 5 % of L0 with 5 ms jitter;
- electrode thickness follows a constant Hencky ν = 0.25 (the paper's EIG–silicone value);
- dielectric thickness varies along the sample by two sinusoids (2 % and 1 %), normalised
  so that the capacitance-equivalent thickness is the sample's thickness;
- images (:data:`VIEWS`): width view 320 × 560 px at 10 px/mm, thickness view 240 × 480 px
  at 60 px/mm (height capped at 0.9 × the gauge length), Gaussian optics σ = 1.2 px,
  speckle texture fixed to the material, illumination gradient ±8 % and vignette 5–15 %,
  pixel noise σ = 2 grey levels, tilt up to 1°, the sample off-centre by up to 1.5 mm
  (width view) or 0.3 mm (thickness view).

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

The truth
---------
``truth/<sample>.csv`` has one row per frame (``kind = frame``, ``frame`` its file name) and
one per LCR reading (``kind = lcr``), in the order of ``frame_times.csv`` and ``lcr.csv``:
``time_s`` (host clock, as in those files), ``tensile_time_s``, ``extension_mm``,
``nominal_strain`` (x / L0), ``gauge_strain``, ``width_mm`` and ``thickness_mm`` (gauge
electrode width and capacitance-equivalent dielectric thickness), ``imaged_mm`` (frames:
the width, or the mean local dielectric thickness along the frame's centre column),
``electrode_thickness_mm``, ``nu_w``, ``nu_t`` (Hencky, at the gauge strain),
``capacitance_pf`` (true active capacitance, tabs excluded) and ``series_resistance_ohm``.
``truth/campaign.json`` holds the campaign's constants and every sample's drawn parameters
(``clock_offset_s``, ``clock_drift_ppm``, ``c0_pf``, ``tab_capacitance_pf``, ν offsets, ...).
"""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, overload

import click
import cv2
import numpy as np
from scipy.special import ndtr

from stretchcap import paper
from stretchcap._arrays import check_positive
from stretchcap.errors import StretchcapError
from stretchcap.geometry import SensorGeometry, parallel_plate
from stretchcap.pipeline.outputs import atomic_folder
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
    "simulate_campaign",
]

Ratio = Callable[[Any], Any]
RatioSource = Mapping[str, tuple[Ratio, Ratio]] | Callable[[str], tuple[Ratio, Ratio]]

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

VIEWS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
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
GREY = {"white": 215.0, "black": 35.0, "grey": 118.0, "speckle": 7.0, "noise": 2.0}
BLUR_PX = 1.2  # optics [px]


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
    """

    name: str
    length: float
    width: float
    thickness: float
    speed: float = paper.SPEED
    measure_poisson: bool = True
    n_samples: int = 6

    def geometry(self, eps_r: float) -> SensorGeometry:
        """The design's nominal :class:`SensorGeometry` (ours: 15 mm tabs, 5 mm transitions)."""
        return SensorGeometry(self.length, self.width, self.thickness, eps_r)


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
    return _offset_ratio(PAPER_NU_W, dw), _offset_ratio(PAPER_NU_T, dt)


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
        return parallel_plate(
            geometry.eps_r,
            length * (1.0 + strain),
            geometry.width * lateral_stretch(nu_w(strain), strain),
            geometry.thickness * lateral_stretch(nu_t(strain), strain),
        )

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
class _Sample:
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

    def ratios(self) -> tuple[Ratio, Ratio]:
        """The sample's true (ν_w, ν_t): the design's curves shifted by its own offsets."""
        (nu_w, nu_t), deltas = self.base_ratios, (self.nu_w_offset, self.nu_t_offset)
        return _offset_ratio(nu_w, deltas[0]), _offset_ratio(nu_t, deltas[1])

    @property
    def speed(self) -> float:
        """Crosshead speed of the design's test [m/s]."""
        return DESIGNS[self.design].speed


@overload
def _offset_ratio(ratio: PoissonCurve, delta: float) -> PoissonCurve: ...
@overload
def _offset_ratio(ratio: Ratio, delta: float) -> Ratio: ...
def _offset_ratio(ratio: Ratio, delta: float) -> Ratio:
    if isinstance(ratio, PoissonCurve):
        return ratio.with_coefficients((ratio.coefficients[0] + delta, *ratio.coefficients[1:]))
    return lambda strain: np.asarray(ratio(strain)) + delta


def _draw_sample(
    design: Design,
    number: int,
    view: str | None,
    ratios: tuple[Ratio, Ratio],
    eps_r: float,
    seed: int,
    design_index: int,
    frame_scale: float,
) -> _Sample:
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
    view_cfg = VIEWS[view] if view else {"offset_mm": 0.0}
    return _Sample(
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
        offset=rng.uniform(-1.0, 1.0) * view_cfg["offset_mm"] * 1e-3,
        light=(rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(0.05, 0.15)),
        thickness_waves=waves,
        frame_scale=frame_scale,
        lab_seed=int(rng.integers(2**63)),
        base_ratios=ratios,
    )


def _thickness_profile(sample: _Sample, z: np.ndarray) -> np.ndarray:
    """Local dielectric thickness / sample thickness at material height z [m] above the gauge's end.

    Normalised so that the capacitance-equivalent thickness at rest, 1 / mean(1/t) over the
    stretchable length, is the sample's thickness.
    """

    def raw(zz: np.ndarray) -> np.ndarray:
        return np.asarray(
            1.0 + sum(a * np.sin(2.0 * np.pi * zz / p + ph) for a, p, ph in sample.thickness_waves)
        )

    g = sample.geometry
    grid = np.linspace(-g.transition_length, g.length + g.transition_length, 4001)
    return raw(z) * np.mean(1.0 / raw(grid))


# ---------------------------------------------------------------------------------------------
# the test: motion, clocks, instruments


@dataclass(frozen=True)
class _Test:
    """The programmed pull: hold, constant speed to MAX_STRAIN·L0, hold."""

    l0: float
    speed: float

    @property
    def pull_time(self) -> float:
        return MAX_STRAIN * self.l0 / self.speed

    @property
    def duration(self) -> float:
        return 2.0 * HOLD + self.pull_time

    def extension(self, t: np.ndarray) -> np.ndarray:
        return self.speed * np.clip(np.asarray(t) - HOLD, 0.0, self.pull_time)


def _state(sample: _Sample, test: _Test, t_tensile: np.ndarray) -> dict[str, np.ndarray]:
    """The true state of a sample at tensile-clock times [SI]."""
    g = sample.geometry
    nu_w, nu_t = sample.ratios()
    x = test.extension(t_tensile)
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


def _host_time(sample: _Sample, t_tensile: float | np.ndarray) -> np.ndarray:
    return sample.clock_offset + np.asarray(t_tensile) * (1.0 + sample.clock_drift)


def _tensile_time(sample: _Sample, t_host: np.ndarray) -> np.ndarray:
    return (np.asarray(t_host) - sample.clock_offset) / (1.0 + sample.clock_drift)


def _tensile_log(sample: _Sample, test: _Test, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Bluehill channels: time [s], extension [m], load [N]."""
    g = sample.geometry
    t = np.arange(int(np.floor(test.duration * TENSILE_RATE)) + 1) / TENSILE_RATE
    x = test.extension(t)
    lam = 1.0 + gauge_strain(x, g)
    area = g.width * (g.thickness + 2.0 * g.electrode_thickness)
    load = sample.shear_modulus * (lam - lam**-2) * area
    return {
        "time": t,
        "extension": x + rng.normal(0.0, 1e-6, t.size),
        "load": load + rng.normal(0.0, 0.01) + rng.normal(0.0, 3e-3, t.size),
    }


def _lcr_times(sample: _Sample, test: _Test, rng: np.random.Generator) -> np.ndarray:
    """Host times of the meter's readings: from just after the script starts to after the test."""
    end = _host_time(sample, test.duration) + rng.uniform(1.0, 3.0)
    n = int(np.ceil(end / LCR_INTERVAL)) + 1
    t = rng.uniform(0.1, 0.4) + np.cumsum(LCR_INTERVAL + rng.uniform(0.0, 4e-3, n))
    return t[t <= end]


def _lcr_log(sample: _Sample, state: Mapping[str, np.ndarray], rng: np.random.Generator) -> dict:
    """E4980A Cp-D readings of the true state, Eq S2, with noise."""
    cs = state["capacitance"] + sample.geometry.tab_capacitance
    cp, d = cp_d_reading(
        cs, state["series_resistance"], ELECTRODE["tan_delta"], ELECTRODE["frequency"]
    )
    n = cp.size
    cp = cp + rng.normal(0.0, 1.0, n) * np.hypot(0.02e-12, 5e-4 * cp)
    d = d + rng.normal(0.0, 1.0, n) * np.hypot(5e-5, 5e-3 * d)
    return {"cp": cp, "d": d}


def _series_resistance(sample: _Sample, gauge_strain: np.ndarray) -> np.ndarray:
    """Electrodes' series resistance, R_s = R_□ (L0 / w0) exp(a ε_g) [Ω] (ours)."""
    g = sample.geometry
    squares = g.stretchable_length / g.width
    return sample.sheet_resistance * squares * np.exp(ELECTRODE["strain_exponent"] * gauge_strain)


def _frame_tensile_times(test: _Test, rng: np.random.Generator) -> np.ndarray:
    """Tensile-clock times of the host-triggered frames, every FRAME_STEP of nominal strain."""
    k = np.arange(int(round(MAX_STRAIN / FRAME_STEP)) + 1)
    t = HOLD + k * FRAME_STEP * test.l0 / test.speed + rng.normal(0.0, 5e-3, k.size)
    return np.clip(t, HOLD, HOLD + test.pull_time)


# ---------------------------------------------------------------------------------------------
# frames


def _camera(sample: _Sample) -> tuple[float, int, int]:
    """Scale [px/m] and image size (width, height) [px] of the sample's view."""
    if sample.view is None:
        raise ValueError(f"{sample.id}: a sample without a view has no camera")
    cfg = VIEWS[sample.view]
    ppm = cfg["px_per_mm"] * 1e3 * sample.frame_scale
    w, h = cfg["size"]
    h = min(h / (cfg["px_per_mm"] * 1e3), 0.9 * sample.geometry.length) * ppm
    return ppm, max(16, int(round(w * sample.frame_scale))), max(16, int(round(h)))


def _edge(distance: np.ndarray, sigma: float) -> np.ndarray:
    """Share of a Gaussian-blurred pixel inside a straight edge: Φ(distance / σ), analytic.

    Evaluated only within 6 σ of the edge; 0 or 1 beyond (error < 1e-9).
    """
    d = distance / np.float32(sigma)
    out = (d > 0).astype(np.float32)
    near = np.abs(d) < 6.0
    out[near] = ndtr(d[near])
    return out


def _texture(shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Unit-variance speckle, a grain of a few texels, fixed to the material."""
    tex = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), 1.5)
    return tex / tex.std()


class _Renderer:
    """Renders the frames of one sample; the texture lives in material coordinates."""

    def __init__(self, sample: _Sample, rng: np.random.Generator) -> None:
        self.sample = sample
        self.ppm, self.w, self.h = _camera(sample)
        g = sample.geometry
        self.zc = g.transition_length + g.length / 2.0  # camera centre above the lower tab [m]
        half_h, margin = self.h / 2.0 / self.ppm, 10.0 / self.ppm
        eg_max = float(gauge_strain(MAX_STRAIN * g.stretchable_length, g))
        self.z_lo = (
            min(float(self.material_height(eg_max, np.asarray(-half_h))), g.length / 2.0 - half_h)
            - margin
        )
        self.z_hi = g.length / 2.0 + half_h + margin
        across = (
            g.width if sample.view == "width" else g.thickness * 1.1 + 2 * g.electrode_thickness
        )
        self.x_half = across / 2.0 + 10.0 / self.ppm
        rows = int(np.ceil((self.z_hi - self.z_lo) * self.ppm)) + 1
        cols = int(np.ceil(2.0 * self.x_half * self.ppm)) + 1
        self.texture = _texture((rows, cols), rng)
        self.rng = rng
        jj, ii = np.mgrid[0 : self.h, 0 : self.w].astype(np.float32)
        x = (ii - (self.w - 1) / 2.0) / self.ppm - sample.offset
        z = ((self.h - 1) / 2.0 - jj) / self.ppm
        c, s = np.cos(sample.tilt), np.sin(sample.tilt)
        self.u = (x * c - z * s).astype(np.float32)  # across the sample [m]
        self.v = (x * s + z * c).astype(np.float32)  # along it, from the camera centre [m]
        gx, gy, vig = sample.light
        xn, yn = 2.0 * ii / (self.w - 1) - 1.0, 2.0 * jj / (self.h - 1) - 1.0
        self.light = (1.0 + gx * xn + gy * yn - vig * (xn**2 + yn**2) / 2.0).astype(np.float32)

    def material_height(self, eg: float, v: np.ndarray) -> np.ndarray:
        """Rest height above the gauge's lower end of the material at lab height v [m]."""
        g = self.sample.geometry
        low = g.transition_length * (1.0 + TRANSITION_STRAIN_FACTOR * eg)
        return (self.zc + v - low) / (1.0 + eg)

    def bands(self, state: Mapping[str, float], z0: np.ndarray) -> tuple[float, list]:
        """The view's lateral stretch and its bands, (half extent [m], grey level), in paint order."""
        g = self.sample.geometry
        if self.sample.view == "width":
            return state["width"] / g.width, [(state["width"] / 2.0, GREY["black"])]
        t = state["thickness"] * _thickness_profile(self.sample, z0)
        outer = t / 2.0 + state["electrode_thickness"]
        return state["thickness"] / g.thickness, [(outer, GREY["black"]), (t / 2.0, GREY["white"])]

    def render(self, state: Mapping[str, float]) -> np.ndarray:
        """One 8-bit frame of the sample in ``state`` (scalars at the frame's time)."""
        z0 = self.material_height(float(state["gauge_strain"]), self.v)
        background = GREY["white" if self.sample.view == "width" else "grey"]
        image = np.full((self.h, self.w), background, np.float32)
        sigma = np.hypot(BLUR_PX, 1.0 / np.sqrt(12.0)) / self.ppm  # optics and the pixel's box
        stretch, bands = self.bands(state, z0)
        speckle = GREY["speckle"] * self.sample_texture(self.u / stretch, z0)
        for half, level in bands:
            cover = _edge(self.u + half, sigma) - _edge(self.u - half, sigma)
            image += cover * (level + speckle - image)
        image *= self.light * np.float32(1.0 + self.rng.normal(0.0, 0.01))
        image += GREY["noise"] * self.rng.standard_normal(image.shape, dtype=np.float32)
        return np.clip(np.rint(image), 0, 255).astype(np.uint8)

    def sample_texture(self, x0: np.ndarray, z0: np.ndarray) -> np.ndarray:
        map_x = ((x0 + self.x_half) * self.ppm).astype(np.float32)
        map_y = ((z0 - self.z_lo) * self.ppm).astype(np.float32)
        return cv2.remap(
            self.texture, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )

    def mean_thickness(self, state: Mapping[str, float]) -> float:
        """Mean local dielectric thickness over the frame's rows, at its centre column [m]."""
        z0 = self.material_height(float(state["gauge_strain"]), self.v[:, self.w // 2])
        return float(state["thickness"] * np.mean(_thickness_profile(self.sample, z0)))


# ---------------------------------------------------------------------------------------------
# writers


def _write_bluehill(
    path: Path, sample: _Sample, test: _Test, log: Mapping[str, np.ndarray]
) -> None:
    """Instron Bluehill raw-data CSV in the English layout of the pymechtest fixtures (CRLF)."""
    g = sample.geometry

    def q(v: float) -> str:
        return f'"{v:.5f}"'

    meta = [
        "Specimen number (included),1",
        f'Specimen ID,"{sample.id}"',
        f"Length,{q(round(g.stretchable_length * 1e3, 1))},mm",
        f"Width,{q(DESIGNS[sample.design].width * 1e3)},mm",
        f"Thickness,{q((DESIGNS[sample.design].thickness + 2 * g.electrode_thickness) * 1e3)},mm",
        f"Rate 1,{q(test.speed * 1e3)},mm/s",
        f"Maximum Load,{q(float(np.max(log['load'])))},N",
        "",
        "Time,Extension,Load",
        "(s),(mm),(N)",
    ]
    rows = np.column_stack([log["time"], log["extension"] * 1e3, log["load"]])
    body = "\r\n".join(",".join(f'"{v:.5f}"' for v in row) for row in rows)
    path.write_bytes(("\r\n".join(meta) + "\r\n" + body + "\r\n").encode("ascii"))


def _write_csv(
    path: Path, columns: Mapping[str, Sequence[Any] | np.ndarray], formats: Mapping[str, str]
) -> None:
    """A plain comma-separated file, one format per column, LF line ends."""
    names = list(columns)
    lines = [",".join(names)]
    for row in zip(*(columns[n] for n in names), strict=True):
        lines.append(
            ",".join(_fmt(v, formats.get(n, ".10g")) for n, v in zip(names, row, strict=True))
        )
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def _fmt(v: Any, spec: str) -> str:
    if isinstance(v, str):
        return v
    return "" if not np.isfinite(v) else format(v, spec)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(round(v, 10))
    return json.dumps(str(v))


def _toml(tables: Sequence[tuple[str, Mapping[str, Any]]], header: Mapping[str, Any]) -> str:
    """A TOML document of top-level keys and (array-of-)tables of scalars; ``[[x]]`` names repeat."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in header.items()]
    for name, table in tables:
        lines += ["", name] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# one sample, then the campaign


def _run_sample(sample: _Sample, folder: Path) -> dict[str, Any]:
    """Write one sample's lab files and truth; return its manifest entry and truth record."""
    rng = np.random.default_rng(sample.lab_seed)
    g = sample.geometry
    test = _Test(g.stretchable_length, sample.speed)
    (folder / sample.id).mkdir()
    log = _tensile_log(sample, test, rng)
    _write_bluehill(folder / sample.id / "tensile.csv", sample, test, log)

    t_lcr = _lcr_times(sample, test, rng)
    lcr_state = _state(sample, test, _tensile_time(sample, t_lcr))
    lcr = _lcr_log(sample, lcr_state, rng)
    _write_csv(
        folder / sample.id / "lcr.csv",
        {"time_s": t_lcr, "cp_f": lcr["cp"], "d": lcr["d"]},
        {"time_s": ".3f", "cp_f": ".6e", "d": ".6f"},
    )
    entry: dict[str, Any] = {
        "id": sample.id,
        "design": sample.design,
        "l0_mm": round(g.stretchable_length * 1e3, 1),
        "tensile": f"{sample.id}/tensile.csv",
        "lcr": f"{sample.id}/lcr.csv",
    }
    truth = [("lcr", [""] * t_lcr.size, t_lcr, lcr_state, np.full(t_lcr.size, np.nan))]
    if sample.view is not None:
        t_frames = _frame_tensile_times(test, rng)
        frame_state = _state(sample, test, t_frames)
        names, imaged = _write_frames(sample, folder / sample.id / "frames", frame_state, rng)
        t_host = _host_time(sample, t_frames)
        _write_csv(
            folder / sample.id / "frame_times.csv",
            {"frame": names, "time_s": t_host},
            {"time_s": ".3f"},
        )
        entry.update(
            view=sample.view,
            frames=f"{sample.id}/frames",
            frame_times=f"{sample.id}/frame_times.csv",
            px_per_mm=round(_camera(sample)[0] * 1e-3, 6),
        )
        truth.insert(0, ("frame", names, t_host, frame_state, imaged))
    _write_truth(folder / "truth" / f"{sample.id}.csv", truth)
    return {"entry": entry, "truth": _sample_record(sample, test)}


def _write_frames(
    sample: _Sample, folder: Path, states: Mapping[str, np.ndarray], rng: np.random.Generator
) -> tuple[list[str], np.ndarray]:
    folder.mkdir()
    renderer = _Renderer(sample, rng)
    names, imaged = [], []
    for i in range(states["gauge_strain"].size):
        state = {k: float(v[i]) for k, v in states.items()}
        name = f"frame_{i:04d}.png"
        if not cv2.imwrite(str(folder / name), renderer.render(state)):
            raise StretchcapError(f"could not write frame {folder / name}")
        names.append(name)
        imaged.append(
            renderer.mean_thickness(state) if sample.view == "thickness" else state["width"]
        )
    return names, np.asarray(imaged)


def _write_truth(path: Path, parts: Iterable[tuple]) -> None:
    cols: dict[str, list] = {}
    for kind, names, t_host, st, imaged in parts:
        part = {
            "kind": [kind] * len(names),
            "frame": names,
            "time_s": t_host,
            "tensile_time_s": st["tensile_time_s"],
            "extension_mm": st["extension"] * 1e3,
            "nominal_strain": st["nominal_strain"],
            "gauge_strain": st["gauge_strain"],
            "width_mm": st["width"] * 1e3,
            "thickness_mm": st["thickness"] * 1e3,
            "imaged_mm": imaged * 1e3,
            "electrode_thickness_mm": st["electrode_thickness"] * 1e3,
            "nu_w": st["nu_w"],
            "nu_t": st["nu_t"],
            "capacitance_pf": st["capacitance"] * 1e12,
            "series_resistance_ohm": st["series_resistance"],
        }
        for k, v in part.items():
            cols.setdefault(k, []).extend(list(v))
    _write_csv(path, cols, {"time_s": ".3f", "tensile_time_s": ".5f"})


def _sample_record(sample: _Sample, test: _Test) -> dict[str, Any]:
    g = sample.geometry
    nu_w, nu_t = sample.ratios()
    rec = {
        "design": sample.design,
        "view": sample.view,
        "l0_mm": g.stretchable_length * 1e3,
        "gauge_length_mm": g.length * 1e3,
        "transition_length_mm": g.transition_length * 1e3,
        "tab_length_mm": g.tab_length * 1e3,
        "width_mm": g.width * 1e3,
        "thickness_mm": g.thickness * 1e3,
        "electrode_thickness_mm": g.electrode_thickness * 1e3,
        "precycle_set": sample.precycle_set,
        "c0_pf": g.c0 * 1e12,
        "tab_capacitance_pf": g.tab_capacitance * 1e12,
        "clock_offset_s": sample.clock_offset,
        "clock_drift_ppm": sample.clock_drift * 1e6,
        "nu_w_offset": sample.nu_w_offset,
        "nu_t_offset": sample.nu_t_offset,
        "nu_w_coefficients": list(getattr(nu_w, "coefficients", [])) or None,
        "nu_t_coefficients": list(getattr(nu_t, "coefficients", [])) or None,
        "sheet_resistance_ohm": sample.sheet_resistance,
        "shear_modulus_mpa": sample.shear_modulus * 1e-6,
        "speed_mm_s": test.speed * 1e3,
        "max_extension_mm": MAX_STRAIN * test.l0 * 1e3,
        "hold_s": HOLD,
        "tensile_duration_s": test.duration,
        "tilt_deg": float(np.rad2deg(sample.tilt)),
        "thickness_waves": [
            {"amplitude": a, "period_mm": p * 1e3, "phase_rad": ph}
            for a, p, ph in sample.thickness_waves
        ],
    }
    if sample.view is not None:
        rec["px_per_mm"] = _camera(sample)[0] * 1e-3
        rec["lateral_offset_mm"] = sample.offset * 1e3
    return rec


def _ratio_source(truth_ratios: RatioSource | None) -> Callable[[str], tuple[Ratio, Ratio]]:
    if truth_ratios is None:
        return paper_ratios
    if isinstance(truth_ratios, Mapping):

        def lookup(name: str) -> tuple[Ratio, Ratio]:
            return truth_ratios[name] if name in truth_ratios else paper_ratios(name)

        return lookup
    if callable(truth_ratios):
        return truth_ratios
    raise StretchcapError(f"truth_ratios = {truth_ratios!r}: expected a mapping or a callable")


def _plan(
    designs: Sequence[str] | None,
    samples: int | None,
    seed: int,
    frame_scale: float,
    truth_ratios: RatioSource | None,
) -> list[_Sample]:
    names = list(DESIGNS) if designs is None else list(dict.fromkeys(designs))
    unknown = [n for n in names if n not in DESIGNS]
    if unknown or not names:
        raise StretchcapError(
            f"unknown design {', '.join(map(repr, unknown)) or '(none given)'}; valid: {', '.join(DESIGNS)}"
        )
    if samples is not None and (
        isinstance(samples, bool) or int(samples) != samples or samples < 1
    ):
        raise StretchcapError(f"samples = {samples!r} must be a positive whole number")
    check_positive(frame_scale, "frame_scale")
    ratios = _ratio_source(truth_ratios)
    eps_r = campaign_eps_r()
    plan = []
    for name in names:
        design, pair = DESIGNS[name], _check_pair(ratios(name), name)
        n = design.n_samples if samples is None else int(samples)
        for i in range(1, n + 1):
            view = ("width" if i % 2 else "thickness") if design.measure_poisson else None
            index = list(DESIGNS).index(name)  # a sample's draws do not depend on the others
            plan.append(_draw_sample(design, i, view, pair, eps_r, seed, index, frame_scale))
    return plan


def _check_pair(pair: Any, design: str) -> tuple[Ratio, Ratio]:
    """Refuse truth ratios that are not a pair of callables ν(ε)."""
    if not (isinstance(pair, tuple | list) and len(pair) == 2 and all(map(callable, pair))):
        raise StretchcapError(
            f"truth_ratios for {design!r} = {pair!r}: expected a pair (nu_w, nu_t) of callables"
        )
    return tuple(pair)


def _design_table(design: Design, eps_r: float) -> dict[str, Any]:
    """A design as ``experiment.toml`` states it (field units)."""
    g = design.geometry(eps_r)
    return {
        "length_mm": g.length * 1e3,
        "width_mm": g.width * 1e3,
        "thickness_mm": g.thickness * 1e3,
        "electrode_thickness_mm": g.electrode_thickness * 1e3,
        "eps_r": eps_r,
        "tab_length_mm": g.tab_length * 1e3,
        "transition_length_mm": g.transition_length * 1e3,
        "measure_poisson": design.measure_poisson,
    }


def _manifest(
    plan: Sequence[_Sample], entries: Sequence[dict], seed: int, frame_scale: float
) -> str:
    eps_r = plan[0].geometry.eps_r
    tables: list[tuple[str, Mapping[str, Any]]] = [
        ("[camera]", {"px_per_mm": VIEWS["width"]["px_per_mm"] * frame_scale})
    ]
    for name in dict.fromkeys(s.design for s in plan):
        tables.append((f"[designs.{name}]", _design_table(DESIGNS[name], eps_r)))
    tables += [("[[samples]]", e) for e in entries]
    header = {"schema_version": 1, "name": f"stretchcap virtual campaign (seed {seed})"}
    return _toml(tables, header)


def _campaign_record(
    plan: Sequence[_Sample], records: Sequence[dict], seed: int, frame_scale: float
) -> dict:
    return {
        "schema_version": 1,
        "seed": seed,
        "frame_scale": frame_scale,
        "eps_r": plan[0].geometry.eps_r,
        "transition_strain_factor": TRANSITION_STRAIN_FACTOR,
        "electrode_nu": ELECTRODE_NU,
        "lcr": {**ELECTRODE, "interval_s": LCR_INTERVAL},
        "tensile_rate_hz": TENSILE_RATE,
        "frame_step": FRAME_STEP,
        "max_strain": MAX_STRAIN,
        "designs": {
            n: {
                **_design_table(DESIGNS[n], plan[0].geometry.eps_r),
                "speed_mm_s": DESIGNS[n].speed * 1e3,
                "c0_pf": DESIGNS[n].geometry(plan[0].geometry.eps_r).c0 * 1e12,
            }
            for n in dict.fromkeys(s.design for s in plan)
        },
        "samples": {s.id: r for s, r in zip(plan, records, strict=True)},
    }


def simulate_campaign(
    out: str | os.PathLike,
    designs: Sequence[str] | None = None,
    samples: int | None = None,
    seed: int = 0,
    frame_scale: float = 1.0,
    truth_ratios: RatioSource | None = None,
    progress: bool = False,
    workers: int | None = None,
) -> Path:
    """Simulate a test campaign and write it to the folder ``out``.

    Parameters
    ----------
    out : path-like
        Folder to create; an existing one must be empty. The campaign is written into a
        temporary folder beside it and renamed at the end, so an interrupted run leaves
        nothing half-written.
    designs : sequence of str, optional
        Names from :data:`DESIGNS`; all six when omitted.
    samples : int, optional
        Samples per design; the paper's 6 (4 for prediction-only designs) when omitted.
    seed : int
        Seed of every random draw; the same seed writes the same bytes.
    frame_scale : float
        Scale of the frames' pixel size and count against :data:`VIEWS` [-].
    truth_ratios : mapping or callable, optional
        True Hencky (ν_w, ν_t) of each design as callables of strain, by design name
        (``{"standard": (nu_w, nu_t)}``) or as ``f(design) -> (nu_w, nu_t)``; the paper's
        trends (:func:`paper_ratios`) for the designs not given.
    progress : bool
        Print one line per written sample on stderr.
    workers : int, optional
        Processes writing samples in parallel; ``None`` for one per CPU. The output does
        not depend on it: every sample draws from its own seed.

    Returns
    -------
    pathlib.Path
        The campaign folder (holding ``experiment.toml``).

    Raises
    ------
    StretchcapError
        An unknown design, a bad sample count or scale, or a non-empty ``out``.
    """
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise StretchcapError(
            f"{out}: exists and is not an empty folder; refusing to write into it"
        )
    plan = _plan(designs, samples, seed, frame_scale, truth_ratios)
    with atomic_folder(out) as tmp:
        (tmp / "truth").mkdir()
        results = _run_all(plan, tmp, workers, progress)
        (tmp / "experiment.toml").write_text(
            _manifest(plan, [r["entry"] for r in results], seed, frame_scale), encoding="utf-8"
        )
        record = _campaign_record(plan, [r["truth"] for r in results], seed, frame_scale)
        (tmp / "truth" / "campaign.json").write_text(
            json.dumps(record, indent=1) + "\n", encoding="utf-8"
        )
    return out


def _run_all(
    plan: Sequence[_Sample], folder: Path, workers: int | None, progress: bool
) -> list[dict]:
    """Write every sample, in a process pool when more than one worker is asked for.

    Samples whose ``truth_ratios`` cannot be pickled (a lambda, say) are written here.
    """
    if workers is not None and int(workers) < 1:
        raise StretchcapError(f"workers = {workers!r}: must be at least 1")
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    try:
        pickle.dumps(plan)
    except (pickle.PicklingError, AttributeError, TypeError):
        n = 1
    if n == 1 or len(plan) == 1:
        results = [_run_sample(s, folder) for s in _reporting(plan, progress)]
        return results
    with ProcessPoolExecutor(max_workers=min(n, len(plan))) as pool:
        futures = [pool.submit(_run_sample, s, folder) for s in plan]
        return [f.result() for f, _ in zip(futures, _reporting(plan, progress), strict=True)]


def _reporting(plan: Sequence[_Sample], progress: bool) -> Iterable[_Sample]:
    """The samples, one line on stderr each as it is done when ``progress``."""
    for s in plan:
        yield s
        if progress:
            click.echo(f"simulated {s.id}", err=True)
