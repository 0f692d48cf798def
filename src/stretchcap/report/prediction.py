"""The report's section on designs that carry a prediction: predicted against measured C(ε).

:func:`stretchcap.pipeline.prediction.prediction_check` puts the comparison into
``results.json`` (``designs.NAME.prediction``: numbers and the curves); this module draws
and tabulates it for ``report.html`` from that data alone.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping
from typing import Any

from stretchcap._output import number_text
from stretchcap.report._html import _e, _percent, _strain_pct, _table
from stretchcap.report._plot import _C_LABEL, _PANEL, _STRAIN_LABEL, _pct, _png_bytes

__all__ = ["prediction_section"]


def prediction_section(results: Mapping[str, Any]) -> str:
    """The report's "Prediction against measurement" section: one per design with a prediction.

    For every design whose ``results.json`` entry carries ``prediction`` (a design from
    ``stretchcap design``, :func:`stretchcap.pipeline.prediction.prediction_check`): a
    figure of the predicted C(ε), the same shape with the measured C0, and the samples'
    mean measured C(ε), and a table of C0, gauge factor and C at the largest strain,
    predicted against measured. Empty text when no design has a prediction.
    """
    designs = {n: d["prediction"] for n, d in (results.get("designs") or {}).items()
               if d.get("prediction")}  # fmt: skip
    if not designs:
        return ""  # and no matplotlib: a rerun that copies cached figures does without it
    from matplotlib.figure import Figure

    parts = [
        "<h2>Prediction against measurement</h2>",
        "<p>Designs that carry a prediction (<code>stretchcap design</code>). The error at the "
        "largest strain is the predicted C/C0 with the measured C0 against the samples' mean "
        "measured C, as the demo checks the models; C0 compares the absolute values.</p>",
    ]
    rows = []
    for name, p in designs.items():
        curve = p.get("curve") or {}
        fig = Figure(figsize=_PANEL)
        fig.set_layout_engine("constrained")
        ax = fig.subplots()
        x = _pct(curve.get("strain", []))
        ax.plot(x, curve.get("measured_pf", []), color="k", label="measured (mean of samples)")
        ax.plot(x, curve.get("predicted_pf", []), "--", label="predicted")
        ax.plot(x, curve.get("predicted_with_measured_c0_pf", []), ":",
                label="predicted C/C0 × measured C0")  # fmt: skip
        ax.set(
            xlabel=_STRAIN_LABEL,
            ylabel=_C_LABEL,
            title=f"{name}: ratios {p.get('ratios')}",
        )
        ax.legend(fontsize=8)
        data = base64.b64encode(_png_bytes(fig)).decode("ascii")
        caption = f"Predicted against measured C(ε) of design {name}."
        parts.append(
            f'<figure id="prediction-{_e(name)}"><img src="data:image/png;base64,{data}" '
            f'alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'
        )
        rows.append(
            [(_e(name), False), (_e(p.get("ratios", "—")), False),
             (number_text(p.get("c0_pf"), "{:.2f}"), True),
             (number_text(p.get("measured_c0_pf"), "{:.2f}"), True),
             (_percent(p.get("c0_error")), True),
             (number_text(p.get("gauge_factor"), "{:.3f}"), True),
             (number_text(p.get("measured_gauge_factor"), "{:.3f}"), True),
             (_strain_pct(p.get("strain")), True),
             (number_text(p.get("c_at_max_pf"), "{:.2f}"), True),
             (number_text(p.get("measured_c_at_max_pf"), "{:.2f}"), True),
             (_percent(p.get("error")), True)]
        )  # fmt: skip
    header = ["design", "ratios", "C0 predicted [pF]", "C0 measured [pF]", "C0 error",
              "GF predicted", "GF measured", "largest strain", "C predicted [pF]",
              "C measured [pF]", "error (measured C0)"]  # fmt: skip
    parts.insert(2, _table(header, rows))
    return "\n".join(parts)
