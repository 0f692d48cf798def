"""The per-design summary as rows of plain values, and the text of a fitted ν(ε).

:func:`iter_design_table` gives the rows a front end prints (the CLI's table); each value is
a plain number or string, the ratio source as its machine value and its display text.
:func:`fit_text` is the one formatter of a fitted curve and :func:`number_text` of a number
that may be missing, shared with the report.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from stretchcap.pipeline.results import CampaignResult

__all__ = ["number_text", "fit_text", "iter_design_table"]


def number_text(value: Any, fmt: str = "{:.3g}") -> str:
    """``value`` formatted with ``fmt``; '—' for None, text or a non-finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "—"
    return fmt.format(v) if math.isfinite(v) else "—"


def fit_text(fit: Mapping[str, Any] | None, with_stderr: bool = True) -> str:
    """A fitted ν(ε) curve (its dict) as 'a ± sa + (b ± sb) ε' (ε a fraction); '—' if none."""
    if not fit or not fit.get("coefficients"):
        return "—"
    coefs = list(fit["coefficients"])
    errs = list(fit.get("stderr") or []) if with_stderr else []
    errs += [None] * (len(coefs) - len(errs))
    terms = []
    for k, (c, s) in enumerate(zip(coefs, errs, strict=False)):
        text = number_text(c, "{:.3f}") + ("" if s is None else " ± " + number_text(s, "{:.3f}"))
        terms.append(text if k == 0 else f"({text}) ε" + ("" if k == 1 else f"^{k}"))
    return " + ".join(terms)


def iter_design_table(result: CampaignResult) -> Iterable[dict[str, Any]]:
    """Rows of the per-design summary, one per design, as plain values.

    Each row: ``design``, ``n`` (samples), ``nu_w`` and ``nu_t`` (the Hencky fits as text,
    :func:`fit_text` without standard errors), ``source`` (display text of the ratios'
    source), ``source_value`` (its machine value, as in ``results.json``),
    ``gauge_factor`` [-], ``max_strain`` [-] and ``models`` (model → its two errors at the
    largest strain, fractions), ``n_manifest`` (samples the manifest names for the design)
    and ``n_text`` (``n``, or ``"4 of 6"`` when samples were excluded).
    """
    named = result.results.get("manifest_samples") or {}
    for name, d in result.results["designs"].items():
        p = d["poisson"]
        n, n_manifest = d["n_samples"], named.get(name, d["n_samples"])
        yield {
            "design": name,
            "n": n,
            "n_manifest": n_manifest,
            "n_text": str(n) if n == n_manifest else f"{n} of {n_manifest}",
            "nu_w": fit_text(p.get("nu_w", {}).get("hencky"), with_stderr=False),
            "nu_t": fit_text(p.get("nu_t", {}).get("hencky"), with_stderr=False),
            "source": p.get("source_text", p.get("source", "")),
            "source_value": p.get("source", ""),
            "gauge_factor": d["gauge_factor"],
            "max_strain": d["max_strain"],
            "models": d["models"],
        }
