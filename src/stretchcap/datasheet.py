"""A one-page sensor datasheet per design: metrics, C–ε loops, gauge factor, range, calibration.

:func:`write_datasheets` takes a campaign (``experiment.toml`` or its folder; it runs
:func:`stretchcap.report.analyze` first) or an analysis' results (``results.json`` or its
folder; the campaign it names is read for the cycles), and writes ``datasheet-<design>.html``
and ``datasheet-<design>.pdf`` (Matplotlib's PDF backend) per design.

The cycle metrics (:mod:`stretchcap.cycles`) come from each sample's own files: the series
capacitance Cp (1 + D²) at the sensor's terminals (tabs included) against the nominal
strain ΔL/L0, on the tensile clock through the manifest's ``clock_offset_s`` or, when it has
none, the offset anchored at the first dwell (:func:`stretchcap.cycles.anchored_offset`). A
sample with no complete cycle (a single pull) gives no cycle metrics; the datasheet says so.
The mean ± standard deviation of each metric is across the samples of the design (each
sample's mean over its settled cycles).
"""

from __future__ import annotations

import base64
import html
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from stretchcap._output import write_bytes_atomic, write_text_atomic
from stretchcap.cycles import CycleReport, analyze_cycles, anchored_offset, segment
from stretchcap.errors import StretchcapError
from stretchcap.io._json import load_json
from stretchcap.io.model_file import from_file_dict

__all__ = ["SampleCycles", "DesignSheet", "sample_cycles", "design_sheets", "write_datasheets"]


@dataclass(frozen=True)
class SampleCycles:
    """One sample's cyclic record and its cycle report (None for a single pull)."""

    sample: str
    strain: np.ndarray
    capacitance: np.ndarray
    report: CycleReport | None
    note: str = ""


@dataclass(frozen=True)
class DesignSheet:
    """What one design's datasheet shows (SI; fractions as fractions)."""

    design: str
    results: dict[str, Any]
    samples: list[SampleCycles]
    rows: list[tuple[str, str]] = field(default_factory=list)


def sample_cycles(sample: Any) -> SampleCycles:
    """The cycles of one manifest sample (:class:`stretchcap.io.manifest.Sample`)."""
    from stretchcap.io import read_lcr, read_tensile
    from stretchcap.measurement import series_capacitance

    tensile, _ = read_tensile(sample.tensile, sample.tensile_format)
    lcr, _ = read_lcr(sample.lcr)
    c = lcr["capacitance_f"].to_numpy(float)
    if "dissipation" in lcr:
        c = np.asarray(series_capacitance(c, lcr["dissipation"].to_numpy(float)))
    t, x = tensile["time_s"].to_numpy(float), tensile["extension_m"].to_numpy(float)
    t_host = lcr["time_s"].to_numpy(float)
    strain = x / sample.l0
    if sample.clock_offset_s is not None:
        tau = float(sample.clock_offset_s)
    else:
        tau = anchored_offset(t, x, t_host, c).offset_s
    # the readings on the tensile clock: strain and capacitance pair up reading by reading
    inside = (t_host - tau >= t[0]) & (t_host - tau <= t[-1])
    eps = np.interp(t_host[inside] - tau, t, strain)
    cs = c[inside]
    if not segment(strain).cycles:
        return SampleCycles(sample.id, eps, cs, None, "a single pull: no complete cycle")
    report = analyze_cycles(eps, cs, segment(eps).cycles, time=t_host[inside])
    return SampleCycles(sample.id, eps, cs, report)


def _mean_std(values: list[float], scale: float = 1.0, digits: int = 3) -> str:
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=float) * scale
    if not v.size:
        return "–"
    if v.size == 1:
        return f"{v[0]:.{digits}g}"
    return f"{v.mean():.{digits}g} ± {v.std(ddof=1):.2g} (n = {v.size})"


def _rows(results: dict[str, Any], samples: list[SampleCycles]) -> list[tuple[str, str]]:
    """The metrics table: (quantity, value) in the field's units."""
    rows = [
        ("samples", str(results.get("n_samples", len(samples)))),
        ("C0, active area (analysis) [pF]", f"{results.get('c0_pf', float('nan')):.4g}"),
        ("gauge factor (analysis)", f"{results.get('gauge_factor', float('nan')):.3g}"),
        ("working range, strain [%]", f"0 – {100 * results.get('max_strain', float('nan')):.0f}"),
    ]
    reps = [s.report for s in samples if s.report is not None]
    if not reps:
        return rows + [("cycle metrics", "none: no sample has a complete load–unload cycle")]

    def stat(name: str) -> list[float]:
        return [r.statistics[name]["mean"] if name in r.statistics else float("nan") for r in reps]

    rows += [
        ("hysteresis [% FS]", _mean_std(stat("hysteresis_fs"), 100)),
        ("loop area [pF]", _mean_std(stat("loop_area"), 1e12)),
        ("linearity, best fit [% FS]", _mean_std(stat("linearity_fs"), 100)),
        ("linearity, terminal [% FS]", _mean_std(stat("linearity_terminal_fs"), 100)),
        ("GF loading", _mean_std(stat("gauge_factor_loading"))),
        ("GF unloading", _mean_std(stat("gauge_factor_unloading"))),
        ("C0 at the terminals [pF]", _mean_std(stat("c0"), 1e12, 4)),
        (
            "C0 drift over the test (at rest length) [pF]",
            _mean_std([(r.c0_drift or {}).get("total", np.nan) for r in reps], 1e12),
        ),
        (
            "C0 drift per cycle [pF]",
            _mean_std([(r.c0_drift or {}).get("per_cycle", np.nan) for r in reps], 1e12),
        ),
        (
            "span drift over the test [pF]",
            _mean_std([(r.span_drift or {}).get("total", np.nan) for r in reps], 1e12),
        ),
        (
            "span drift per cycle [pF]",
            _mean_std([(r.span_drift or {}).get("per_cycle", np.nan) for r in reps], 1e12),
        ),
        (
            "repeatability, loading [% FS]",
            _mean_std([r.repeatability_fs["loading"] or np.nan for r in reps], 100),
        ),
        (
            "settled by cycle",
            _mean_std([np.nan if r.settled_cycle is None else r.settled_cycle for r in reps]),
        ),
    ]
    return rows


def _read_model(path: Path) -> dict[str, Any]:
    """A ``model-<design>.json`` beside the results: read bounded (a regular file, size- and
    depth-capped) and its schema checked, so a broken file is an InputFileError naming it."""
    model = load_json(path)
    from_file_dict(model, str(path))
    return cast(dict[str, Any], model)


def _calibration_text(model: dict[str, Any] | None) -> str:
    if model is None:
        return "no calibrated model file"
    params = ", ".join(
        f"{k} = {', '.join(f'{c:.4g}' for c in v['coefficients'])}"
        for k, v in model.get("parameters", {}).items()
        if isinstance(v, dict) and "coefficients" in v
    )
    return f"model {model.get('model')}, C0 = {model.get('c0_pf', float('nan')):.4g} pF; {params}"


def _figure(sheet: DesignSheet, calibration: str) -> Any:
    """The page: title, metrics table, C–ε loops and GF per cycle (a Matplotlib figure)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.27, 11.69))  # A4 [in]
    fig.suptitle(f"stretchcap datasheet: {sheet.design}", fontsize=14)
    ax_t = fig.add_axes((0.08, 0.58, 0.84, 0.34))
    ax_t.axis("off")
    table = ax_t.table(
        cellText=[list(r) for r in sheet.rows], colLabels=["quantity", "value"], loc="upper center"
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ax_l = fig.add_axes((0.1, 0.3, 0.8, 0.24))
    ax_g = fig.add_axes((0.1, 0.07, 0.8, 0.16))
    for s in sheet.samples:
        ax_l.plot(100 * s.strain, s.capacitance * 1e12, lw=0.6, label=s.sample)
        if s.report is not None:
            ax_g.plot(
                [m.index for m in s.report.cycles],
                np.array([m.gauge_factor_loading for m in s.report.cycles], dtype=float),
                "o-",
                ms=3,
                label=f"{s.sample} loading",
            )
    ax_l.set(xlabel="strain [%]", ylabel="C at the terminals [pF]", title="C–ε loops")
    ax_g.set(xlabel="cycle", ylabel="GF", title="gauge factor per cycle")
    for ax in (ax_l, ax_g):
        if ax.lines:
            ax.legend(fontsize=6)
    fig.text(0.08, 0.015, f"calibration: {calibration}", fontsize=7)
    return fig


def design_sheets(results: dict[str, Any], campaign: Any | None) -> list[DesignSheet]:
    """One :class:`DesignSheet` per design of ``results.json``, with the samples' cycles."""
    sheets = []
    for name, res in results.get("designs", {}).items():
        samples = [] if campaign is None else [sample_cycles(s) for s in campaign.samples_of(name)]
        sheets.append(DesignSheet(name, res, samples, _rows(res, samples)))
    return sheets


def read_results(path: Path) -> dict[str, Any]:
    """``results.json`` as a mapping whose ``designs`` maps each name to a mapping, or an
    InputFileError (exit 2) naming the file and what is wrong (trust round two, item 4).

    Read by :func:`stretchcap.io.results_file.read_results` (the bounded JSON reader; an
    object with a known ``schema_version``, its numbers checked), then its designs checked."""
    from stretchcap.errors import InputFileError
    from stretchcap.io.results_file import read_results as read_results_file

    results = read_results_file(path)
    designs = results.get("designs")
    if not isinstance(designs, dict) or not designs:
        raise InputFileError(path, f"'designs' is {designs!r:.40}: no design to write a sheet of")
    for name, entry in designs.items():
        if not isinstance(entry, dict):
            raise InputFileError(path, f"designs.{name}: {entry!r:.40}, not an object")
    if results.get("experiment") is not None and not isinstance(results["experiment"], str):
        raise InputFileError(path, "'experiment': not a path (a string)")
    return results


def _locate(source: str | os.PathLike, out: Path, force: bool) -> tuple[dict[str, Any], Path, Any]:
    """(results, results folder, campaign or None) for an EXPERIMENT or a RESULTS source."""
    from stretchcap.io import read_manifest

    src = Path(source)
    folder = src if src.is_dir() else src.parent
    if (folder / "results.json").exists() and (src.is_dir() or src.name == "results.json"):
        results = read_results(folder / "results.json")
        exp = results.get("experiment")
        campaign = None
        if exp and (Path(exp) / "experiment.toml").exists():
            campaign = read_manifest(Path(exp) / "experiment.toml")[0]
        return results, folder, campaign
    toml = src if src.suffix == ".toml" else src / "experiment.toml"
    if not toml.exists():
        raise StretchcapError(
            f"{source}: neither a campaign (experiment.toml) nor results (results.json)"
        )
    from stretchcap.report import analyze

    analysis = out / "analysis"
    analyze(toml, analysis, force=force)
    return read_results(analysis / "results.json"), analysis, read_manifest(toml)[0]


def write_datasheets(
    source: str | os.PathLike, out: str | os.PathLike | None = None, force: bool = False
) -> list[Path]:
    """Write ``datasheet-<design>.html`` and ``.pdf`` per design into ``out``; return their paths.

    Parameters
    ----------
    source : path-like
        A campaign (``experiment.toml`` or its folder; analyzed into ``out/analysis``) or
        results (``results.json`` or its folder).
    out : path-like, optional
        Output folder [default: the results' folder].
    force : bool
        Replace an existing ``out/analysis``.
    """
    out_dir = Path(out) if out is not None else None
    results, folder, campaign = _locate(source, out_dir or Path(source), force)
    out_dir = out_dir or folder
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for sheet in design_sheets(results, campaign):
        model_path = folder / f"model-{sheet.design}.json"
        model = _read_model(model_path) if model_path.exists() else None
        calibration = _calibration_text(model)
        fig = _figure(sheet, calibration)
        pdf, png = io.BytesIO(), io.BytesIO()
        fig.savefig(pdf, format="pdf")
        fig.savefig(png, format="png", dpi=90)
        # each file complete or not there: written through a temporary file and a rename
        page = out_dir / f"datasheet-{sheet.design}.html"
        write_text_atomic(page, _html(sheet, calibration, png.getvalue()))
        write_bytes_atomic(out_dir / f"datasheet-{sheet.design}.pdf", pdf.getvalue())
        written += [page, out_dir / f"datasheet-{sheet.design}.pdf"]
    return written


def _html(sheet: DesignSheet, calibration: str, png: bytes) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(q)}</td><td>{html.escape(v)}</td></tr>" for q, v in sheet.rows
    )
    notes = "".join(
        f"<li>{html.escape(s.sample)}: {html.escape(s.note)}</li>" for s in sheet.samples if s.note
    )
    image = base64.b64encode(png).decode("ascii")
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>datasheet {html.escape(sheet.design)}</title></head>"
        f"<body><h1>Sensor datasheet: {html.escape(sheet.design)}</h1><table>{rows}</table>"
        f"<p>Calibration: {html.escape(calibration)}</p><ul>{notes}</ul>"
        f"<img alt='C–ε loops and GF' src='data:image/png;base64,{image}'></body></html>\n"
    )
