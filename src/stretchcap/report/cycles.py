"""The report's section on cyclic tests (issue 14; definitions in ``docs/cycles.md``)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from stretchcap._output import number_text
from stretchcap.report._html import _e, _table

__all__ = ["cycles_section"]

_CYCLE_ROWS = (
    ("hysteresis [% FS]", "hysteresis_fs", 100.0),
    ("loop area [pF]", "loop_area_pf", 1.0),
    ("linearity, best fit [% FS]", "linearity_fs", 100.0),
    ("gauge factor, loading", "gauge_factor_loading", 1.0),
    ("gauge factor, unloading", "gauge_factor_unloading", 1.0),
    ("C0 at the terminals [pF]", "c0_pf", 1.0),
    ("C0 drift over the test [pF]", "c0_drift_pf", 1.0),
    ("settled by cycle", "settled_by", 1.0),
)


def cycles_section(designs: Mapping[str, Mapping[str, Any]]) -> str:
    """One section per design whose tests have more than one cycle: its cycle metrics as
    mean ± standard deviation across samples (``results.json``'s ``"cycles"``, docs/cycles.md);
    empty when no design has one."""
    parts = []
    for name, d in designs.items():
        cyc = d.get("cycles")
        if not cyc or not any(s.get("n_cycles", 0) > 1 for s in cyc["samples"].values()):
            continue
        rows = []
        for label, key, scale in _CYCLE_ROWS:
            m = cyc["metrics"].get(key) or {}
            mean, std = m.get("mean"), m.get("std")
            text = number_text(None if mean is None else scale * mean, "{:.4g}")
            if std is not None:
                text += " ± " + number_text(scale * std, "{:.2g}")
            rows.append([(_e(label), False), (text, True), (_e(m.get("n", 0)), True)])
        fit = {sid: s.get("fit_cycle") for sid, s in cyc["samples"].items()}
        parts += [
            f"<h3>Cyclic tests: design {_e(name)}</h3>",
            f"<p>{_e(cyc.get('output', ''))}; the fits use cycle "
            + _e(", ".join(f"{v} ({k})" for k, v in fit.items()))
            + " (setting <code>cycle</code> = "
            + f"{_e(json.dumps(cyc.get('fit_cycle_setting')))}).</p>",
            _table(["metric", "mean ± sd across samples", "samples"], rows),
        ]
    return "" if not parts else "<h2>Cyclic tests</h2>" + "".join(parts)
