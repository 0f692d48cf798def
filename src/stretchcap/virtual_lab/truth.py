"""The virtual lab's truth: what really happened, written beside the lab files.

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

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap.virtual_lab.physics import (
    ELECTRODE,
    ELECTRODE_NU,
    FRAME_STEP,
    HOLD,
    LCR_INTERVAL,
    MAX_STRAIN,
    TENSILE_RATE,
    TRANSITION_STRAIN_FACTOR,
    Pull,
    Sample,
)
from stretchcap.virtual_lab.render import camera
from stretchcap.virtual_lab.writers import design_table, write_csv

__all__ = ["write_truth", "sample_record", "campaign_record"]


def write_truth(path: Path, parts: Iterable[tuple]) -> None:
    """Write ``truth/<sample>.csv``, one row per frame or reading, in the parts' order.

    Each part is ``(kind, frame names, host times [s], true state [SI], imaged [m])``.
    """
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
    write_csv(path, cols, {"time_s": ".3f", "tensile_time_s": ".5f"})


def sample_record(sample: Sample, pull: Pull) -> dict[str, Any]:
    """A sample's entry of ``truth/campaign.json``: its drawn parameters (field units)."""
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
        "speed_mm_s": pull.speed * 1e3,
        "max_extension_mm": MAX_STRAIN * pull.l0 * 1e3,
        "hold_s": HOLD,
        "tensile_duration_s": pull.duration,
        "tilt_deg": float(np.rad2deg(sample.tilt)),
        "thickness_waves": [
            {"amplitude": a, "period_mm": p * 1e3, "phase_rad": ph}
            for a, p, ph in sample.thickness_waves
        ],
    }
    if sample.view is not None:
        rec["px_per_mm"] = camera(sample)[0] * 1e-3
        rec["lateral_offset_mm"] = sample.offset * 1e3
    return rec


def campaign_record(
    plan: Sequence[Sample], records: Sequence[dict], seed: int, frame_scale: float
) -> dict:
    """``truth/campaign.json``: the campaign's constants, designs and every sample's record."""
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
            s.design: {
                **design_table(s.design_spec, s.geometry.eps_r),
                "speed_mm_s": s.speed * 1e3,
                "c0_pf": s.design_spec.geometry(s.geometry.eps_r).c0 * 1e12,
            }
            for s in (
                next(s for s in plan if s.design == n)
                for n in dict.fromkeys(s.design for s in plan)
            )
        },
        "samples": {s.id: r for s, r in zip(plan, records, strict=True)},
    }
