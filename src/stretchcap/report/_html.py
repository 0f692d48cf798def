"""HTML helpers of the report page: escaped text, tables and the text of a fraction as %."""

from __future__ import annotations

import html
from collections.abc import Iterable
from typing import Any

from stretchcap._output import number_text

__all__ = ["_e", "_percent", "_strain_pct", "_table"]


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _table(header: Iterable[str], rows: Iterable[Iterable[tuple[str, bool]]]) -> str:
    """HTML table; each cell is (already escaped text, is_number)."""
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f'<td class="num">{t}</td>' if n else f"<td>{t}</td>" for t, n in r)
        + "</tr>"
        for r in rows
    )  # fmt: skip
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _percent(value: Any) -> str:
    return number_text(None if value is None else 100.0 * float(value), "{:+.1f} %")


def _strain_pct(value: Any) -> str:
    return number_text(None if value is None else 100.0 * float(value), "{:.0f} %")
