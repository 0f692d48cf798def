"""``cycles``: hysteresis, linearity, gauge factor and C0 of each cycle of one file."""

from __future__ import annotations

import json
from typing import Any

import click

from stretchcap.cli._common import FORMAT, cli, emit
from stretchcap.errors import StretchcapError

# the output's field unit: (name, factor from SI)
_UNITS = {"capacitance_f": ("pF", 1e12), "stress_pa": ("MPa", 1e-6), "load_n": ("N", 1.0)}


def _scaled(value: float | None, factor: float) -> float | None:
    return None if value is None else value * factor


def cycles_object(cycle_file: Any, report: Any) -> dict[str, Any]:
    """The JSON object of ``cycles``: per cycle and across cycles, in the field's units."""
    unit, k = _UNITS[cycle_file.signal_name]
    x_unit, kx = ("-", 1.0) if cycle_file.strain_unit == "-" else ("mm", 1e3)
    area_unit = unit if x_unit == "-" else f"{unit}·mm"
    rows = [
        {
            "index": m.index,
            "hysteresis_fs": m.hysteresis_fs,
            "loop_area": m.loop_area * k * kx,
            "linearity_fs": m.linearity_fs,
            "linearity_terminal_fs": m.linearity_terminal_fs,
            "gauge_factor_loading": m.gauge_factor_loading,
            "gauge_factor_unloading": m.gauge_factor_unloading,
            "c0_pf": _scaled(m.c0, 1e12),
            "rest_strain": m.rest_strain,
            "span_pf": _scaled(m.span, 1e12),
            "full_scale": m.full_scale * k,
            "rate_per_s": m.rate,
        }
        for m in report.cycles
    ]
    stats = {}
    for name, s in report.statistics.items():
        f = 1e12 if name == "c0" else k * kx if name == "loop_area" else 1.0
        key = "c0_pf" if name == "c0" else name
        stats[key] = {"mean": s["mean"] * f, "std": _scaled(s["std"], f), "n": s["n"]}
    drift, span = report.c0_drift, report.span_drift
    return {
        "source": cycle_file.source,
        "layout": cycle_file.layout,
        "output": "capacitance" if cycle_file.capacitance else cycle_file.signal_name,
        "units": {"loop_area": area_unit, "full_scale": unit, "strain": x_unit},
        "cycles": rows,
        "settled_cycle": report.settled_cycle,
        "statistics": stats,
        "repeatability_fs": report.repeatability_fs,
        "c0_drift_pf": None if drift is None else {key: v * 1e12 for key, v in drift.items()},
        "span_drift_pf": None if span is None else {key: v * 1e12 for key, v in span.items()},
        "span_strain": report.span_strain,
        "rates": report.rates,
        "notes": report.notes,
    }


@cli.command("cycles")
@click.argument("file", metavar="FILE", type=click.Path(exists=True, dir_okay=False))
@FORMAT
def cycles_cmd(file: str, fmt: str) -> None:
    """Cycle metrics of one file: hysteresis, loop area, linearity, GF per branch, C0
    (referred to the rest length), and the drift of C0 and of the span.

    FILE: a CSV with strain (fraction), capacitance_pf and optionally time_s; a StretchSense
    bench table; or a Bluehill log (a mechanical test: stress against strain, no GF or C0).
    Fractions of full scale are fractions (0.017 = 1.7 % FS).
    """
    from stretchcap._output import jsonable
    from stretchcap.cycles import read_cycle_file

    cycle_file = read_cycle_file(file)
    if not cycle_file.cycles:
        raise StretchcapError(
            f"{file}: no complete load–unload cycle"
            + (f" ({'; '.join(cycle_file.notes)})" if cycle_file.notes else "")
        )
    obj = cycles_object(cycle_file, cycle_file.report())
    drift, span = obj["c0_drift_pf"], obj["span_drift_pf"]
    if fmt == "json":
        click.echo(json.dumps(jsonable(obj)))
        return
    names = [
        "index",
        "hysteresis_fs",
        "loop_area",
        "linearity_fs",
        "gauge_factor_loading",
        "gauge_factor_unloading",
        "c0_pf",
    ]
    columns = {n: [float("nan") if r[n] is None else r[n] for r in obj["cycles"]] for n in names}
    columns["index"] = [r["index"] for r in obj["cycles"]]
    title = f"{file}: {len(obj['cycles'])} cycles, loop area in {obj['units']['loop_area']}"
    if drift is not None:
        title += (
            f"; C0 (at rest length) drift {drift['total']:+.3g} pF "
            f"({drift['per_cycle']:+.3g} pF per cycle)"
        )
    if span is not None:
        title += f"; span drift {span['total']:+.3g} pF ({span['per_cycle']:+.3g} pF per cycle)"
    emit(columns, fmt, {"title": title})
    for note in obj["notes"]:
        click.echo(f"note: {note}", err=True)
