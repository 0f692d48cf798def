"""Cyclic tests in the analysis: the cycle metrics of a sample and of a design, and the cycle
that feeds the fits.

A test with at least :data:`~stretchcap.paper.CYCLE_ANALYSIS_MIN_CYCLES` complete cycles is
cyclic. Its cycles are found on the strain of the LCR readings (tensile clock,
:func:`stretchcap.cycles.segment`) and their metrics computed
(:func:`stretchcap.cycles.analyze_cycles`) on the series capacitance at the terminals (the
RC-corrected C, tabs included, as the datasheet and the virtual lab's truth use it) against
that strain. :attr:`AnalysisSettings.cycle` picks the cycle whose loading branch (and the
readings at rest before it) feeds the ν and C fits; see ``docs/cycles.md``.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import AnalysisSettings, SampleResult

if TYPE_CHECKING:  # stretchcap.cycles (SciPy) is imported where a record is segmented: a
    from stretchcap.cycles import Cycle  # cached rerun does not need it

__all__ = ["cycle_record", "choose_cycle", "frame_window", "design_cycles", "METRICS"]

METRICS = (
    ("hysteresis_fs", 1.0, "hysteresis_fs"),
    ("loop_area", 1e12, "loop_area_pf"),
    ("linearity_fs", 1.0, "linearity_fs"),
    ("linearity_terminal_fs", 1.0, "linearity_terminal_fs"),
    ("gauge_factor_loading", 1.0, "gauge_factor_loading"),
    ("gauge_factor_unloading", 1.0, "gauge_factor_unloading"),
    ("c0", 1e12, "c0_pf"),
)
"""(metric of :class:`~stretchcap.cycles.CycleMetrics`, factor SI → field unit, key in
``results.json``)."""


def cyclic_cycles(strain: np.ndarray) -> list[Cycle] | None:
    """The complete cycles of a record, or None when it is not a cyclic test (fewer than
    :data:`~stretchcap.paper.CYCLE_ANALYSIS_MIN_CYCLES`, or no segmentation)."""
    from stretchcap.cycles import segment

    finite = strain[np.isfinite(strain)]
    if finite.size < 2 or finite.size != strain.size:
        return None
    try:
        cycles = segment(strain).cycles
    except StretchcapError:
        return None
    return cycles if len(cycles) >= paper.CYCLE_ANALYSIS_MIN_CYCLES else None


def cycle_record(
    strain: np.ndarray, capacitance: np.ndarray, time: np.ndarray, cycles: list[Cycle]
) -> dict[str, Any]:
    """The JSON-able (SI) cycle record of a sample: per-cycle metrics and those across cycles.

    Raises
    ------
    StretchcapError
        No cycle whose metrics can be computed.
    """
    from stretchcap.cycles import analyze_cycles

    report = analyze_cycles(strain, capacitance, cycles, time=time)
    per_cycle = []
    for m in report.cycles:
        row = asdict(m)
        row["strain_range"] = list(m.strain_range)
        per_cycle.append(row)
    return {
        "n_cycles": len(cycles),
        "settled_cycle": report.settled_cycle,
        "per_cycle": per_cycle,
        "statistics": report.statistics,
        "repeatability_fs": report.repeatability_fs,
        "c0_drift": report.c0_drift,
        "span_drift": report.span_drift,
        "rates": report.rates,
        "notes": report.notes,
    }


def choose_cycle(
    record: dict[str, Any], cycles: list[Cycle], settings: AnalysisSettings, result: SampleResult
) -> Cycle:
    """The cycle whose loading branch feeds the fits (:attr:`AnalysisSettings.cycle`).

    ``"settled"``: the first cycle after the metrics settle, the last one (with a note) when
    they do not; an integer: that cycle (0-based).

    Raises
    ------
    StretchcapError
        An integer cycle the test does not have, or a setting that is neither.
    """
    choice = settings.cycle
    if choice == "settled":
        index = record["settled_cycle"]
        if index is None:
            index = record["per_cycle"][-1]["index"]
            result.notes.append(
                f"the cycle metrics do not settle over {len(cycles)} cycles: "
                f"cycle {index} (the last) feeds the fits"
            )
    elif isinstance(choice, int) and not isinstance(choice, bool):
        index = choice
    else:
        raise StretchcapError(f"settings.cycle = {choice!r}: expected 'settled' or a cycle number")
    if not 0 <= index < len(cycles):
        raise StretchcapError(
            f"sample {result.id}: cycle {index} asked for the fits, but the test has "
            f"{len(cycles)} cycles (0 … {len(cycles) - 1})"
        )
    record["fit_cycle"] = index
    return cycles[index]


def frame_window(
    record: dict[str, Any], windows: list[tuple[float, float]], frame_time: np.ndarray
) -> tuple[float, float]:
    """The time window [s] of the loading branch whose frames give ν: the fit cycle's, or,
    when it has no frame, the last earlier cycle's that has (noted in the record).

    ``windows`` are the loading branches' (start, end) on the tensile clock, by cycle.

    Raises
    ------
    StretchcapError
        No frame in the loading branch of the fit cycle or of any cycle before it.
    """
    fit = int(record["fit_cycle"])
    for index in range(fit, -1, -1):
        lo, hi = windows[index]
        if np.any((frame_time >= lo) & (frame_time <= hi)):
            record["frames_cycle"] = index
            if index != fit:
                record["notes"].append(
                    f"no frame in cycle {fit}'s loading branch: ν from cycle {index}'s frames"
                )
            return lo, hi
    raise StretchcapError(f"no frame in the loading branch of cycle {fit} or of any before it")


def _spread(values: list[float]) -> dict[str, Any]:
    """Mean, sample standard deviation (None for n < 2) and n of the finite values."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if not v.size:
        return {"mean": None, "std": None, "n": 0}
    std = float(np.std(v, ddof=1)) if v.size > 1 else None
    return {"mean": float(np.mean(v)), "std": std, "n": int(v.size)}


def _sample_entry(rec: dict[str, Any]) -> dict[str, Any]:
    """One sample's cycles in ``results.json`` (field units)."""
    entry: dict[str, Any] = {
        "n_cycles": rec["n_cycles"],
        "settled_cycle": rec["settled_cycle"],
        "fit_cycle": rec.get("fit_cycle"),
        "frames_cycle": rec.get("frames_cycle"),
        "index": [m["index"] for m in rec["per_cycle"]],
    }
    for name, factor, key in METRICS:
        entry[key] = [None if m[name] is None else m[name] * factor for m in rec["per_cycle"]]
    for key in ("c0_drift", "span_drift"):  # a record cached before span_drift lacks it
        drift = rec.get(key)
        entry[f"{key}_pf"] = None if drift is None else {k: v * 1e12 for k, v in drift.items()}
    entry["repeatability_fs"] = rec["repeatability_fs"]
    entry["notes"] = list(rec["notes"])
    return entry


def design_cycles(results: list[SampleResult], settings: AnalysisSettings) -> dict[str, Any] | None:
    """A design's ``"cycles"`` entry of ``results.json``, or None when no sample is cyclic.

    Per metric the mean ± sample standard deviation across the cyclic samples of each
    sample's mean over its settled cycles (field units: pF, fractions); ``c0_drift_pf`` and
    ``span_drift_pf`` the spread of the samples' total offset and span drifts,
    ``settled_by`` of their settling cycles.
    """
    recs = [(r.id, r.cycles) for r in results if r.cycles is not None]
    if not recs:
        return None
    metrics: dict[str, Any] = {}
    for name, factor, key in METRICS:
        means = [rec["statistics"].get(name, {}).get("mean") for _, rec in recs]
        metrics[key] = _spread([np.nan if m is None else m * factor for m in means])
    for key in ("c0_drift", "span_drift"):
        totals = [(rec.get(key) or {}).get("total", np.nan) * 1e12 for _, rec in recs]
        metrics[f"{key}_pf"] = _spread(totals)
    metrics["settled_by"] = _spread(
        [np.nan if rec["settled_cycle"] is None else rec["settled_cycle"] for _, rec in recs]
    )
    return {
        "n_samples": len(recs),
        "fit_cycle_setting": settings.cycle,
        "output": "series capacitance at the terminals (tabs included) against ΔL/L0",
        "metrics": metrics,
        "samples": {sid: _sample_entry(rec) for sid, rec in recs},
    }
