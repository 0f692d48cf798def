"""The report page (:func:`write_report`): ``report.html`` and one page per sample.

``report.html`` embeds its figures as base64 PNG, with inline CSS and no external resources:
the per-design summary (with a warning badge where a ratio rests on fewer than three samples
or a bootstrap was impossible), the models at the largest strain, the excluded samples, the
paper's figures (each caption with its number of samples), an index of the samples linking
each one's page, and the analysis settings. Its size grows with the designs, not the
samples (a row of the index per sample). Each sample's checks (its clock sync, frames with
the gauge's edges, RC correction, ν against the design mean, flagged frames and notes) are
a page of their own, ``samples/<ID>.html`` beside the report (:func:`write_sample_pages`),
which links the figures' PNG files: opened, and its images loaded, on demand.
"""

from __future__ import annotations

import base64
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import quote

import pandas as pd

from stretchcap._output import fit_text, number_text, safe_file_name, safe_file_names
from stretchcap.report._html import _e, _percent, _strain_pct, _table
from stretchcap.report._plot import _campaign, _png_bytes
from stretchcap.report.cycles import cycles_section
from stretchcap.report.data import FigureData
from stretchcap.report.figures import CAPTIONS, REPORT_FIGURES, make_figures, sample_counts
from stretchcap.report.marks import ratio_warnings
from stretchcap.report.prediction import prediction_section
from stretchcap.report.samples import flagged_frames

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "SAMPLE_PAGES",
    "sample_section",
    "samples_section",
    "write_report",
    "write_sample_pages",
]


# ---------------------------------------------------------------------------------------------
# report.html

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;max-width:70em;margin:2em auto;
padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:2em}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f0f3f7}td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:1.5em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444;max-width:60em}.meta{color:#555}code{font-size:.9em}
.badge{display:inline-block;background:#fff3cd;color:#7a4d00;border:1px solid #e0b64a;
border-radius:.8em;padding:0 .5em;margin:.1em .2em;font-size:.8em;white-space:nowrap}
section.sample{border-top:1px solid #ddd;margin-top:1.5em}
section.sample figure{display:inline-block;vertical-align:top;max-width:48%;margin:.5em 1%}
"""


def _badges(warnings: Iterable[str]) -> str:
    """Warning badges (escaped), one per warning."""
    return "".join(f'<span class="badge" title="{_e(w)}">⚠ {_e(w)}</span>' for w in warnings)


def _summary_table(
    designs: Mapping[str, Mapping[str, Any]],
    manifest: Mapping[str, int] | None = None,
    models: pd.DataFrame | None = None,
) -> str:
    rows = []
    for name, d in designs.items():
        p = d.get("poisson") or {}
        fits = [((p.get(key) or {}).get("hencky")) for key in ("nu_w", "nu_t", "sum")]
        source = p.get("source_text", p.get("source", "—"))  # schema 1 held the text in source
        n = d.get("n_samples", "—")
        named = (manifest or {}).get(name)
        n_text = f"{n} of {named} (see excluded samples)" if named and named != n else n
        rows.append(
            [(_e(name) + _badges(ratio_warnings(name, d, models)), False), (_e(n_text), True),
             (_e(source), False),
             (number_text(d.get("c0_pf"), "{:.2f}"), True), (_strain_pct(d.get("max_strain")), True),
             (number_text(d.get("gauge_factor"), "{:.3f}"), True)]
            + [(_e(fit_text(f)), False) for f in fits]
        )  # fmt: skip
    header = ["design", "n", "ν source", "C0 [pF]", "max strain", "gauge factor",
              "ν_w (Hencky)", "ν_t (Hencky)", "ν_w + ν_t"]  # fmt: skip
    return _table(header, rows)


def _model_table(designs: Mapping[str, Mapping[str, Any]]) -> str:
    rows = [
        [(_e(name), False), (_e(model), False),
         (_percent(err.get("capacitance_error_at_max")), True),
         (_percent(err.get("strain_error_at_max")), True)]
        for name, d in designs.items()
        for model, err in (d.get("models") or {}).items()
    ]  # fmt: skip
    if not rows:
        return "<p>No model was evaluated.</p>"
    header = ["design", "model", "capacitance error at max strain",
              "error of the strain read at max strain"]  # fmt: skip
    return _table(header, rows)


def _physics_truth_section(designs: Mapping[str, Mapping[str, Any]]) -> str:
    """The physical lab's truth (results schema 4): each model's C/C0 against the solved
    sensor's, and the measured ν against the solve's section means and free edge; empty
    for a campaign without ``truth/physics.json``."""
    solved = {n: d for n, d in designs.items() if d.get("truth_error")}
    if not solved:
        return ""
    rows = [
        [(_e(name), False), (_e(model), False), (_percent(err), True)]
        for name, d in solved.items()
        for model, err in d["truth_error"].items()
    ]  # fmt: skip
    nu_rows = [
        [(_e(name), False), (_e(k), False)]
        + [(number_text(v.get(key), "{:.3f}"), True) for key in ("measured", "fe_mean", "fe_edge")]
        for name, d in solved.items()
        for k, v in (d.get("truth_poisson") or {}).items()
    ]
    return "\n".join([
        "<h2>Against the solved sensor (physical lab)</h2>",
        "<p>(C/C0) of each model at the largest strain over the finite-element solve's "
        "(truth/physics.json), minus 1; then the Hencky ratios measured there beside the "
        "solve's section means and free-edge values.</p>",
        _table(["design", "model", "C/C0 error against the solve"], rows),
        _table(["design", "ratio", "measured", "FE mean", "FE free edge"], nu_rows),
    ])  # fmt: skip


def _excluded_table(results: Mapping[str, Any]) -> str:
    """Samples left out (per design, then any others the results name) and designs left out."""
    designs = results.get("designs") or {}
    listed = {
        (name, str(sample)): reason
        for name, d in designs.items()
        for sample, reason in (d.get("excluded") or {}).items()
    }
    named = {sample for _, sample in listed}
    for sample, reason in (results.get("excluded_samples") or {}).items():
        if str(sample) not in named:
            listed[("—", str(sample))] = reason
    for name, reason in (results.get("design_errors") or {}).items():
        listed[(str(name), "(the whole design)")] = reason
    if not listed:
        return "<p>No sample was excluded.</p>"
    rows = [[(_e(d), False), (_e(s), False), (_e(r), False)] for (d, s), r in listed.items()]
    return _table(["design", "sample", "reason"], rows)


def _notes_table(
    designs: Mapping[str, Mapping[str, Any]], samples: Mapping[str, Any] | None = None
) -> str:
    """Per-sample notes of the analysis (frames flagged and left out, failed plausibility
    checks, ...), when it made any: from ``samples`` (schema 3, excluded samples too), else
    from the designs' entries."""
    if samples:
        per = [(str(e.get("design", "—")), str(sid), e.get("notes") or [])
               for sid, e in samples.items()]  # fmt: skip
    else:
        per = [(name, str(sample), notes) for name, d in designs.items()
               for sample, notes in (d.get("notes") or {}).items()]  # fmt: skip
    rows = [
        [(_e(name), False), (_e(sample), False), (_e(note), False)]
        for name, sample, notes in per
        for note in ([notes] if isinstance(notes, str) else notes)
    ]
    return "" if not rows else "<h3>Notes</h3>" + _table(["design", "sample", "note"], rows)


def _flatten(value: Any, prefix: str = "") -> list[tuple[str, Any]]:
    if isinstance(value, Mapping) and value:
        return [kv for k, v in value.items() for kv in _flatten(v, f"{prefix}{k}.")]
    return [(prefix.rstrip("."), value)]


def _settings_table(settings: Mapping[str, Any] | None) -> str:
    if not settings:
        return "<p>No settings recorded.</p>"
    rows = [
        [(f"<code>{_e(k)}</code>", False), (f"<code>{_e(json.dumps(v, default=str))}</code>", False)]
        for k, v in _flatten(settings)
    ]  # fmt: skip
    return _table(["setting", "value"], rows)


def _img(figure_id: str, figure: Any, caption: str) -> str:
    """A figure with its PNG embedded as base64 and its caption."""
    data = base64.b64encode(_png_bytes(figure)).decode("ascii")
    return (
        f'<figure id="{_e(figure_id)}"><img src="data:image/png;base64,{data}" '
        f'alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'
    )


def _figure_html(name: str, figure: Any, data: FigureData) -> str:
    paper = name.removeprefix("figure_").replace("cde", "c–e")
    entry = REPORT_FIGURES.get(name)
    if entry is None or entry.recreates:
        caption = f"Recreates Figure {paper} of the paper for campaign {data.campaign}. "
    else:
        caption = f"Campaign {data.campaign}. "
    caption += CAPTIONS.get(name, "") + " " + sample_counts(name, data)
    return _img(name, figure, caption)


_SAMPLE_CAPTIONS = {
    "sync": "Clock-sync check of sample {s} (n = 1): extension (grey) and capacitance (blue) "
    "on the tensile clock after the LCR log's offset; the title gives the offset ± its "
    "standard uncertainty.",
    "frames": "The first, middle and last loading frame of sample {s} (n = 1) with the edges "
    "the gauge detected (red) and its measuring window (yellow dashed).",
    "rc": "Size of the series-RC correction of sample {s} (n = 1) against strain: "
    "C_s/C_p − 1 (zero where the log has no D or Rp, or the correction is off).",
    "nu": "Sample {s}'s own Hencky ratio per frame (points, flagged frames left out; bars: "
    "± the gauge's standard uncertainty u(ν), its random and systematic parts in quadrature) "
    "against its design's mean ± one standard deviation over n samples (n in the legend).",
}


def _offset_text(results: Mapping[str, Any], design: str, sample: str) -> str:
    offsets = ((results.get("designs") or {}).get(design) or {}).get("clock_offsets_s") or {}
    pair = offsets.get(sample)
    if not pair or pair[0] is None:
        return "clock offset: not estimated (the sample was left out before)"
    return f"clock offset of the LCR log: {pair[0]:.3f} ± {pair[1]:.3f} s"


def _flagged_table(poisson: pd.DataFrame | None, sample: str) -> str:
    rows = [[(_e(f), False), (_e(e), True), (_e(w), False)]
            for f, e, w in flagged_frames(poisson, sample)]  # fmt: skip
    if not rows:
        return "<p>No frame of this sample was flagged.</p>"
    return "<h4>Flagged frames (left out of ν)</h4>" + _table(["frame", "strain", "why"], rows)


SAMPLE_PAGES = "samples"
"""The per-sample pages' folder beside ``report.html``: ``<ID>.html`` (:func:`write_sample_pages`)."""


def _href(target: Path, page_dir: Path) -> str:
    """``target`` as a link from a page in ``page_dir``: relative, percent-encoded, escaped."""
    return _e(quote(Path(os.path.relpath(target, page_dir)).as_posix()))


def _sample_img(figure_id: str, figure: Any, caption: str, page_dir: Path) -> str:
    """A sample's figure: its PNG file linked (loaded when the page is opened), a Figure
    embedded."""
    if hasattr(figure, "savefig"):
        return _img(figure_id, figure, caption)
    png = Path(figure[0] if isinstance(figure, tuple) else figure)
    return (
        f'<figure id="{_e(figure_id)}"><img src="{_href(png, page_dir)}" loading="lazy" '
        f'alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'
    )


def sample_section(
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None,
    sid: str,
    figures: Mapping[str, Any],
    page_dir: Path,
    not_drawn: str | None = None,
) -> str:
    """One sample's section: its clock offset, why it was excluded, its notes, its figures
    (:data:`_SAMPLE_CAPTIONS`) or, with ``not_drawn``, why they were not drawn, and its
    flagged frames."""
    entry = (results.get("samples") or {}).get(sid) or {}
    design = str(entry.get("design", "—"))
    anchor = "sample-" + safe_file_name(sid)
    parts = [
        f'<section class="sample" id="{_e(anchor)}">',
        f"<h3>Sample {_e(sid)} (design {_e(design)})</h3>",
        f"<p>{_e(_offset_text(results, design, sid))}</p>",
    ]
    if entry.get("excluded"):
        parts.append(_badges(["excluded"]) + f" {_e(entry['excluded'])}")
    notes = entry.get("notes") or []
    if notes:
        parts.append("<ul>" + "".join(f"<li>{_e(n)}</li>" for n in notes) + "</ul>")
    for name, fig in figures.items():
        caption = _SAMPLE_CAPTIONS.get(name, "{s}").format(s=sid)
        parts.append(_sample_img(f"{anchor}-{name}", fig, caption, page_dir))
    if not_drawn is not None and not figures:
        why = f" ({not_drawn})" if not_drawn else ""
        parts.append(f'<p class="not-drawn">figures not drawn{_e(why)}</p>')
    parts += [_flagged_table(poisson, sid), "</section>"]
    return "".join(parts)


def write_sample_pages(
    folder: str | Path,
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None = None,
    sample_figures: Mapping[str, Mapping[str, Figure | Path | str]] | None = None,
    not_drawn: Mapping[str, str] | None = None,
) -> dict[str, Path]:
    """One page per sample of ``results["samples"]``, ``folder/<ID>.html``: its
    :func:`sample_section`, the figures' PNG files linked (a Figure is embedded), or for a
    sample of ``not_drawn`` (sample id → why) a line saying why they were not drawn. A page
    does not grow with the campaign, and ``report.html`` links each one.

    Returns
    -------
    dict
        Sample id → the page written.
    """
    out = Path(folder)
    samples = results.get("samples") or {}
    if not samples:
        return {}
    out.mkdir(parents=True, exist_ok=True)
    campaign = _campaign(results)
    pages = {}
    for sid, stem in safe_file_names(str(s) for s in samples).items():
        figures = (sample_figures or {}).get(sid) or {}
        body = sample_section(results, poisson, sid, figures, out, (not_drawn or {}).get(sid))
        page = out / f"{stem}.html"
        page.write_text(
            "<!DOCTYPE html>\n"
            '<html lang="en"><head><meta charset="utf-8">'
            f"<title>stretchcap: sample {_e(sid)} of {_e(campaign)}</title>"
            f"<style>{_CSS}</style></head><body>"
            f'<p class="meta"><a href="../report.html#samples">report of campaign '
            f"{_e(campaign)}</a></p>{body}</body></html>",
            encoding="utf-8",
        )
        pages[sid] = page
    return pages


def samples_section(
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None,
    pages: Mapping[str, Path],
    report_dir: Path,
) -> str:
    """The report's index of the per-sample pages: one row per sample of
    ``results["samples"]`` (design, excluded or not, notes and flagged frames counted) with
    the link to its page; no figure."""
    samples = results.get("samples") or {}
    if not samples:
        return ""
    rows = []
    for sid, entry in samples.items():
        sid = str(sid)
        link = (
            f'<a href="{_href(pages[sid], report_dir)}">{_e(sid)}</a>' if sid in pages else _e(sid)
        )
        status = _badges(["excluded"]) if entry.get("excluded") else "included"
        rows.append([(link, False), (_e(entry.get("design", "—")), False), (status, False),
                     (str(len(entry.get("notes") or [])), True),
                     (str(len(flagged_frames(poisson, sid))), True)])  # fmt: skip
    return "".join([
        '<h2 id="samples">Per-sample checks</h2>',
        "<p>One page per sample, to audit each step: its clock sync, frames with the "
        "gauge's edges, RC correction, ν against its design and flagged frames (opened "
        "from the link).</p>",
        _table(["sample", "design", "status", "notes", "flagged frames"], rows),
    ])  # fmt: skip


def write_report(
    path: str | Path,
    results: Mapping[str, Any],
    poisson: pd.DataFrame | None = None,
    poisson_mean: pd.DataFrame | None = None,
    capacitance: pd.DataFrame | None = None,
    models: pd.DataFrame | None = None,
    figures: Mapping[str, Figure | Path | str | tuple[Any, ...]] | None = None,
    sample_figures: Mapping[str, Mapping[str, Figure | Path | str]] | None = None,
    *,
    not_drawn: Mapping[str, str] | None = None,
    data: FigureData | None = None,
) -> Path:
    """Write ``report.html`` (figures, tables, settings and the index of the samples) and
    each sample's page, ``samples/<ID>.html`` beside it (:func:`write_sample_pages`); the
    path of ``report.html`` returned.

    Parameters
    ----------
    path : str or path-like
        The HTML file to write.
    results : dict
        The campaign's results (the ``results.json`` schema).
    poisson, poisson_mean, capacitance, models : pandas.DataFrame, optional
        The tidy tables; the figures drawn from them when ``figures`` is not given.
    figures : mapping, optional
        Figure name → Figure, PNG path, or (PNG, SVG) paths as :func:`write_figures` returns;
        drawn from the tables when omitted.
    sample_figures, not_drawn : mapping, optional
        Sample id → figure name (``sync``, ``frames``, ``rc``, ``nu``) → Figure or PNG path
        (:func:`write_sample_figures`), shown on the sample's page (a path linked, a Figure
        embedded); sample id → why its figures were not drawn (``--sample-figures``).
    data : FigureData, optional
        What the figures show (captions count its samples); else from the tables.
    """
    if data is None:
        data = FigureData.from_files(results, poisson, poisson_mean, capacitance, models)
    if figures is None:
        figures = make_figures(data)
    campaign = _campaign(results)
    designs = results.get("designs") or {}
    out = Path(path)
    pages = write_sample_pages(out.parent / SAMPLE_PAGES, results, poisson, sample_figures,
                               not_drawn)  # fmt: skip
    per_sample = samples_section(results, poisson, pages, out.parent)
    meta = (
        f"stretchcap {_e(results.get('stretchcap_version', '?'))} · results schema "
        f"{_e(results.get('schema_version', '?'))} · strain errors are of the strain a "
        "controller would read through the model, relative to the measured fit's strain"
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>stretchcap report: {_e(campaign)}</title><style>{_CSS}</style></head><body>",
        f"<h1>stretchcap report: campaign {_e(campaign)}</h1>",
        f'<p class="meta">{meta}</p>',
        "<h2>Excluded samples</h2>",
        _excluded_table(results),
        _notes_table(designs, results.get("samples")),
        "<h2>Summary per design</h2>",
        "<p>Hencky Poisson's ratios as linear fits ν(ε) = a + b ε (ε strain as a fraction), "
        "± the coefficients' standard errors.</p>",
        _summary_table(designs, results.get("manifest_samples"), models),
        "<h2>Models at the largest strain</h2>",
        "<p>Relative errors against the measured capacitance's linear fit (−14 % = 14 % low).</p>",
        _model_table(designs),
        _physics_truth_section(designs),
        cycles_section(designs),
        prediction_section(results),
        "<h2>Figures</h2>",
        *(_figure_html(name, fig, data) for name, fig in figures.items()),
        per_sample,
        "<h2>Settings used</h2>",
        _settings_table(results.get("settings")),
        "</body></html>",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(parts), encoding="utf-8")
    return out
