"""The per-design summary as rows of plain values, ready to print.

:func:`iter_design_table` gives the rows a front end prints (the CLI's table): the rows of
:meth:`CampaignResult.design_rows <stretchcap.pipeline.results.CampaignResult.design_rows>`
with the fitted ν(ε) as text (:func:`stretchcap._output.fit_text`) and the sample count as
it is shown. The text is made from the result, never the other way round: a text table is
presentation (it belongs with the report) and the records know nothing of it.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from stretchcap._output import fit_text
from stretchcap.pipeline.results import CampaignResult

__all__ = ["iter_design_table"]


def iter_design_table(result: CampaignResult) -> Iterable[dict[str, Any]]:
    """Rows of the per-design summary, one per design, as plain values.

    Each row: ``design``, ``n`` (samples), ``nu_w`` and ``nu_t`` (the Hencky fits as text,
    :func:`~stretchcap._output.fit_text` without standard errors), ``source`` (display text
    of the ratios' source), ``source_value`` (its machine value, as in ``results.json``),
    ``gauge_factor`` [-], ``max_strain`` [-] and ``models`` (model → its two errors at the
    largest strain, fractions), ``n_manifest`` (samples the manifest names for the design)
    ``n_text`` (``n``, or ``"4 of 6"`` when samples were excluded), ``flags`` (the band's:
    ``band-from-one-sample``) and ``warning`` (the design's, or None).
    """
    for r in result.design_rows():
        n, n_manifest = r["n"], r["n_manifest"]
        yield {
            "design": r["design"],
            "n": n,
            "n_manifest": n_manifest,
            "n_text": str(n) if n == n_manifest else f"{n} of {n_manifest}",
            "nu_w": fit_text(r["nu_w"], with_stderr=False),
            "nu_t": fit_text(r["nu_t"], with_stderr=False),
            **{k: r[k] for k in ("source", "source_value", "gauge_factor", "max_strain", "models")},
            "flags": r["flags"],
            "warning": r["warning"],
            "n_by_direction": r["n_by_direction"],
        }
