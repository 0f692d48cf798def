"""The virtual lab's opt-in cyclic profile: cycles at one or more speeds with dwells.

In a displacement-controlled test the grips set the strain, so the capacitance's hysteresis
comes from what lags behind it (ours, parameters in ``truth/campaign.json``):

- **viscoelastic lateral contraction**: each lateral Hencky strain h = ln λ relaxes toward its
  equilibrium h_eq = −ν(ε) ln(1 + ε) (Eq 3) through a standard linear solid,
  h = (1 − β) h_eq + β q with τ dq/dt = h_eq − q (integrated exactly, as
  :func:`scipy.signal.lsim` would), for the gauge and the transitions, width and thickness
  alike (β :data:`~stretchcap.paper.CYCLIC_DELAYED_SHARE`, τ :data:`~stretchcap.paper.CYCLIC_TAU`);
- **Mullins-type damage** of the first cycle: with m(t) the largest gauge strain so far over
  the profile's largest, the shear modulus is μ (1 − d_μ m) and the electrodes' sheet
  resistance R□ (1 + d_R m) (:data:`~stretchcap.paper.MULLINS_MODULUS`,
  :data:`~stretchcap.paper.MULLINS_RESISTANCE`), so the first loading differs from the rest.

The true hysteresis and C0 drift (:func:`true_cycle_metrics`) are those of the noiseless
series capacitance against the nominal strain at the LCR times, by the same definitions the
analysis uses (:mod:`stretchcap.cycles`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.signal

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.geometry import parallel_plate
from stretchcap.poisson import lateral_stretch
from stretchcap.virtual_lab.physics import (
    ELECTRODE,
    ELECTRODE_NU,
    HOLD,
    MAX_STRAIN,
    TENSILE_RATE,
    TRANSITION_STRAIN_FACTOR,
    Sample,
    gauge_strain,
)

__all__ = [
    "CyclicProfile",
    "CyclicPull",
    "cyclic_state",
    "cyclic_tensile_log",
    "true_cycle_metrics",
]

_GRID_STEP = 5e-3  # [s], the time step on which the lag is integrated (ours)


@dataclass(frozen=True)
class CyclicProfile:
    """What ``simulate_campaign(profile=...)`` runs instead of the single pull.

    Parameters
    ----------
    cycles : int
        Load–unload cycles at each speed.
    dwell_s : float
        Hold at each turning point [s].
    speed_factors : tuple of float
        Crosshead speeds as multiples of the design's speed, one block of ``cycles`` each.
    tau_s, delayed_share, mullins_modulus, mullins_resistance : float
        The lag and the damage (module notes).
    """

    cycles: int = paper.CYCLIC_CYCLES
    dwell_s: float = paper.CYCLIC_DWELL
    speed_factors: tuple[float, ...] = (1.0,)
    tau_s: float = paper.CYCLIC_TAU
    delayed_share: float = paper.CYCLIC_DELAYED_SHARE
    mullins_modulus: float = paper.MULLINS_MODULUS
    mullins_resistance: float = paper.MULLINS_RESISTANCE

    def __post_init__(self) -> None:
        if isinstance(self.cycles, bool) or int(self.cycles) != self.cycles or self.cycles < 1:
            raise StretchcapError(f"cycles = {self.cycles!r}: must be a whole number >= 1")
        if not self.dwell_s >= 0:
            raise StretchcapError(f"dwell_s = {self.dwell_s!r}: must be >= 0 [s]")
        if not self.speed_factors or not all(f > 0 for f in self.speed_factors):
            raise StretchcapError(f"speed_factors = {self.speed_factors!r}: must be > 0")
        if not (self.tau_s > 0 and 0 <= self.delayed_share <= 1):
            raise StretchcapError("tau_s must be > 0 and delayed_share within [0, 1]")
        if not (0 <= self.mullins_modulus < 1 and self.mullins_resistance >= 0):
            raise StretchcapError("mullins_modulus must be within [0, 1), mullins_resistance >= 0")

    def record(self) -> dict[str, Any]:
        """The profile's entry of ``truth/campaign.json``."""
        return {
            "cycles": int(self.cycles),
            "dwell_s": self.dwell_s,
            "speed_factors": list(self.speed_factors),
            "tau_s": self.tau_s,
            "delayed_share": self.delayed_share,
            "mullins_modulus": self.mullins_modulus,
            "mullins_resistance": self.mullins_resistance,
        }


@dataclass(frozen=True)
class CyclicPull:
    """The programmed cyclic motion: hold, then cycles 0 → MAX_STRAIN·L0 → 0 with dwells, hold.

    Has the attributes of :class:`~stretchcap.virtual_lab.physics.Pull` the writers use
    (``l0``, ``speed`` and ``pull_time`` of the first ramp, ``duration``, ``extension``).
    """

    l0: float
    design_speed: float
    profile: CyclicProfile

    def __post_init__(self) -> None:
        p, limit = self.profile, paper.MAX_CYCLIC_RECORD_S
        ramps = sum(2 * MAX_STRAIN * self.l0 / (self.design_speed * f) for f in p.speed_factors)
        turns = 2 * int(p.cycles) * len(p.speed_factors)
        duration = 2 * HOLD + int(p.cycles) * ramps + (turns - 1) * p.dwell_s  # as knots', fast
        if not duration <= limit:
            raise StretchcapError(
                f"cycles = {p.cycles} and dwell_s = {p.dwell_s:g} s (--cycles, --dwell-s): a "
                f"record of {duration / 3600:.4g} h; at most {limit / 3600:g} h (our limit, "
                "paper.MAX_CYCLIC_RECORD_S)"
            )

    @property
    def speed(self) -> float:
        """Crosshead speed of the first ramp [m/s]."""
        return self.design_speed * self.profile.speed_factors[0]

    @property
    def pull_time(self) -> float:
        """Duration of the first ramp [s]."""
        return MAX_STRAIN * self.l0 / self.speed

    @cached_property
    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] and extensions [m] of the piecewise-linear motion."""
        top = MAX_STRAIN * self.l0
        t, x = [0.0, HOLD], [0.0, 0.0]
        for factor in self.profile.speed_factors:
            ramp = top / (self.design_speed * factor)
            for _ in range(int(self.profile.cycles)):
                for level in (top, 0.0):
                    t += [t[-1] + ramp, t[-1] + ramp + self.profile.dwell_s]
                    x += [level, level]
        t[-1] = t[-2] + HOLD
        return np.array(t), np.array(x)

    @property
    def duration(self) -> float:
        """Duration of the whole test [s]."""
        return float(self.knots[0][-1])

    def extension(self, t: Any) -> np.ndarray:
        """Grip extension [m] at tensile-clock times ``t`` [s]."""
        return np.interp(np.asarray(t, dtype=float), *self.knots)


def _lagged(t: np.ndarray, h_eq: np.ndarray, profile: CyclicProfile) -> np.ndarray:
    """h = (1 − β) h_eq + β q, τ dq/dt = h_eq − q, q(0) = h_eq(0) = 0.

    On the uniform grid ``t`` with h_eq linear between its points (the first-order hold of
    ``scipy.signal.lsim``), the lag's exact step is a two-tap recursion, run by
    ``scipy.signal.lfilter``: q[k+1] = a q[k] + b₁ h[k+1] + b₀ h[k], a = exp(−Δt/τ),
    b₁ = 1 − (τ/Δt)(1 − a), b₀ = 1 − a − b₁ (lsim steps in Python, 40× slower here).
    """
    dt = float(t[1] - t[0])
    a = float(np.exp(-dt / profile.tau_s))
    b1 = 1.0 - profile.tau_s / dt * -np.expm1(-dt / profile.tau_s)
    q = scipy.signal.lfilter([b1, 1.0 - a - b1], [1.0, -a], h_eq)
    return (1.0 - profile.delayed_share) * h_eq + profile.delayed_share * q


def _history(sample: Sample, pull: CyclicPull) -> dict[str, np.ndarray]:
    """The lagged lateral Hencky strains of gauge and transitions on a fine time grid."""
    g = sample.geometry
    nu_w, nu_t = sample.ratios()
    t = np.arange(0.0, pull.duration + _GRID_STEP, _GRID_STEP)
    eg = gauge_strain(pull.extension(t), g)
    out = {"t": t}
    for part, eps in (("gauge", eg), ("transition", TRANSITION_STRAIN_FACTOR * eg)):
        for side, nu in (("w", nu_w), ("t", nu_t)):
            h_eq = -np.asarray(nu(eps), dtype=float) * np.log1p(eps)
            out[f"{part}_{side}"] = _lagged(t, h_eq, pull.profile)
    return out


def _damage(pull: CyclicPull, t: np.ndarray) -> np.ndarray:
    """m(t): the largest extension so far over the profile's largest [-]."""
    tk, xk = pull.knots
    grid = np.union1d(tk, t)
    reached = np.maximum.accumulate(np.interp(grid, tk, xk))
    return np.interp(t, grid, reached) / (MAX_STRAIN * pull.l0)


def cyclic_state(sample: Sample, pull: CyclicPull, t_tensile: np.ndarray) -> dict[str, np.ndarray]:
    """The true state at tensile-clock times [SI], the keys of ``physics.true_state``."""
    g = sample.geometry
    t = np.asarray(t_tensile, dtype=float)
    hist = _history(sample, pull)
    lam = {k: np.exp(np.interp(t, hist["t"], v)) for k, v in hist.items() if k != "t"}
    x = pull.extension(t)
    eg = gauge_strain(x, g)
    et = TRANSITION_STRAIN_FACTOR * eg

    def plate(length: float, strain: np.ndarray, part: str) -> np.ndarray:
        return parallel_plate(
            g.eps_r,
            length * (1.0 + strain),
            g.width * lam[f"{part}_w"],
            g.thickness * lam[f"{part}_t"],
        )

    with np.errstate(invalid="ignore", divide="ignore"):
        nu_eff = {s: -np.log(lam[f"gauge_{s}"]) / np.log1p(eg) for s in ("w", "t")}
    nu_w, nu_t = sample.ratios()
    squares = g.stretchable_length / g.width
    resistance = sample.sheet_resistance * (
        1.0 + pull.profile.mullins_resistance * _damage(pull, t)
    )
    return {
        "tensile_time_s": t,
        "extension": x,
        "nominal_strain": x / g.stretchable_length,
        "gauge_strain": eg,
        "width": g.width * lam["gauge_w"],
        "thickness": g.thickness * lam["gauge_t"],
        "electrode_thickness": g.electrode_thickness * lateral_stretch(ELECTRODE_NU, eg),
        "nu_w": np.where(eg > 0, nu_eff["w"], np.asarray(nu_w(eg), dtype=float)),
        "nu_t": np.where(eg > 0, nu_eff["t"], np.asarray(nu_t(eg), dtype=float)),
        "capacitance": plate(g.length, eg, "gauge")
        + 2.0 * plate(g.transition_length, et, "transition"),
        "series_resistance": resistance * squares * np.exp(ELECTRODE["strain_exponent"] * eg),
    }


def cyclic_tensile_log(
    sample: Sample, pull: CyclicPull, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Bluehill channels of the cyclic test: time [s], extension [m], load [N] (softened μ)."""
    g = sample.geometry
    t = np.arange(int(np.floor(pull.duration * TENSILE_RATE)) + 1) / TENSILE_RATE
    x = pull.extension(t)
    lam = 1.0 + gauge_strain(x, g)
    area = g.width * (g.thickness + 2.0 * g.electrode_thickness)
    mu = sample.shear_modulus * (1.0 - pull.profile.mullins_modulus * _damage(pull, t))
    return {
        "time": t,
        "extension": x + rng.normal(0.0, 1e-6, t.size),
        "load": mu * (lam - lam**-2) * area + rng.normal(0.0, 0.01) + rng.normal(0.0, 3e-3, t.size),
    }


def true_cycle_metrics(sample: Sample, state: dict[str, np.ndarray]) -> dict[str, Any]:
    """True per-cycle hysteresis and C0 and the C0 and span drifts, from the noiseless series C
    [field units].

    ``state`` is the true state at the LCR times; the series capacitance is the active one
    plus the tabs, against the nominal strain, through :mod:`stretchcap.cycles`.
    """
    from stretchcap.cycles import analyze_cycles, segment

    strain = state["nominal_strain"]
    c = state["capacitance"] + sample.geometry.tab_capacitance
    report = analyze_cycles(strain, c, segment(strain).cycles)
    drift = report.c0_drift or {}
    return {
        "hysteresis_fs": [m.hysteresis_fs for m in report.cycles],
        "linearity_fs": [m.linearity_fs for m in report.cycles],
        "gauge_factor_loading": [m.gauge_factor_loading for m in report.cycles],
        "c0_pf": [float(m.c0 or 0.0) * 1e12 for m in report.cycles],
        "c0_drift_pf": {k: v * 1e12 for k, v in drift.items()},
        "span_drift_pf": {k: v * 1e12 for k, v in (report.span_drift or {}).items()},
    }
