"""Readers of public hyperelastic reference data: SRMD tensile tests and Treloar (1944).

* :func:`read_srmd` reads a pull-to-failure file of the Soft Robotics Materials Database
  (Marechal et al., Soft Robotics 2020, doi:10.1089/soro.2019.0115): ``;``-separated,
  17 metadata lines, then ``Time (s);True Strain;True Stress (MPa);Engineering Strain;
  Engineering Stress (MPa)``.
* :func:`read_treloar` reads Treloar's uniaxial, pure-shear and equibiaxial data
  (Trans. Faraday Soc. 40 (1944) 59-70) in simcoon's TAB table, three loading cases side by
  side padded with ``NaN``.

Columns are renamed to the package glossary and converted to SI: ``strain`` (engineering,
fraction), ``stress_pa`` (nominal, Pa), ``true_strain``, ``true_stress_pa``, ``time_s``,
``stretch`` and ``mode`` (``uniaxial``, ``pure-shear``, ``equibiaxial``).
"""

from __future__ import annotations

import io
from os import PathLike
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from stretchcap.errors import InputFileError
from stretchcap.io._text import open_regular

__all__ = [
    "read_srmd",
    "parse_srmd",
    "sniff_srmd",
    "read_treloar",
    "parse_treloar",
    "sniff_treloar",
]

MPA = 1e6

_SRMD_COLUMNS = {
    "Time (s)": ("time_s", 1.0),
    "True Strain": ("true_strain", 1.0),
    "True Stress (MPa)": ("true_stress_pa", MPA),
    "Engineering Strain": ("strain", 1.0),
    "Engineering Stress (MPa)": ("stress_pa", MPA),
}
_SRMD_METADATA_LINES = 17

_TRELOAR_CASES = {
    "uniaxial": ("lambda_1", "P1_MPa"),
    "pure-shear": ("lambda_2", "P2_MPa"),
    "equibiaxial": ("lambda_3", "P3_MPa"),
}


def _read_text(fileobj: IO[str] | IO[bytes]) -> str:
    text = fileobj.read()
    if isinstance(text, bytes):
        text = text.decode("ascii", errors="replace")
    return text


def parse_srmd(fileobj: IO[str] | IO[bytes], name: str = "<srmd>") -> tuple[pd.DataFrame, dict]:
    """Parse an SRMD tensile-test file from an open file.

    Parameters
    ----------
    fileobj : file-like
        Text or binary file positioned at its start.
    name : str
        Name used in error messages.

    Returns
    -------
    data : pandas.DataFrame
        Columns ``time_s`` [s], ``true_strain`` [-], ``true_stress_pa`` [Pa], ``strain``
        (engineering) [-], ``stress_pa`` (nominal, on the initial section) [Pa].
    metadata : dict
        The 15 ``PARAMETER;INFO`` rows (names as in the file, values stripped text), plus
        ``material`` and ``time_monotonic`` (False for the broken time column of
        ``Ecoflex 00-30.csv``; use strain there, see the folder's SOURCE.md).
    """
    lines = _read_text(fileobj).splitlines()
    if len(lines) <= _SRMD_METADATA_LINES or not lines[0].startswith("PARAMETER"):
        raise InputFileError(name, "not an SRMD tensile file (no 'PARAMETER;INFO' header)", line=1)
    metadata: dict[str, Any] = {}
    for row in lines[1 : _SRMD_METADATA_LINES - 1]:
        fields = row.split(";")
        if fields[0].strip():
            metadata[fields[0].strip()] = fields[1].strip() if len(fields) > 1 else ""
    header_line = _SRMD_METADATA_LINES + 1
    body = "\n".join(lines[_SRMD_METADATA_LINES:])
    data = pd.read_csv(io.StringIO(body), sep=";")
    missing = [c for c in _SRMD_COLUMNS if c not in data.columns]
    if missing:
        raise InputFileError(name, f"missing columns {missing}", line=header_line)
    data = data[list(_SRMD_COLUMNS)].apply(pd.to_numeric, errors="coerce")
    bad = data.isna().any(axis=1).to_numpy()
    if bad.any():
        first = int(np.argmax(bad))
        raise InputFileError(name, "non-numeric value", line=header_line + 1 + first)
    data = data.rename(columns={k: v[0] for k, v in _SRMD_COLUMNS.items()})
    for _, (col, scale) in _SRMD_COLUMNS.items():
        data[col] = data[col] * scale
    metadata["material"] = metadata.get("Material", "")
    metadata["time_monotonic"] = bool(np.all(np.diff(data["time_s"].to_numpy()) > 0))
    return data, metadata


def sniff_srmd(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` is an SRMD file: it starts with
    ``PARAMETER`` (what :func:`stretchcap.io.read_uniaxial` has always told it by)."""
    return head.startswith(b"PARAMETER")


def read_srmd(path: str | PathLike) -> tuple[pd.DataFrame, dict]:
    """Read an SRMD tensile-test file; see :func:`parse_srmd` for the columns."""
    path = Path(path)
    with open_regular(path) as f:
        data, metadata = parse_srmd(f, name=str(path))
    metadata["path"] = str(path)
    return data, metadata


def parse_treloar(
    fileobj: IO[str] | IO[bytes], name: str = "<treloar>"
) -> tuple[pd.DataFrame, dict]:
    """Parse Treloar's (1944) three-mode table from an open file.

    Returns
    -------
    data : pandas.DataFrame
        Long format: ``mode`` (``uniaxial``, ``pure-shear``, ``equibiaxial``), ``stretch``
        [-] in the loading direction, ``stress_pa`` nominal (first Piola-Kirchhoff) [Pa].
    metadata : dict
        ``source`` and ``n_points`` per mode.
    """
    table = pd.read_csv(io.StringIO(_read_text(fileobj)), sep="\t")
    table.columns = [c.strip() for c in table.columns]
    frames = []
    for mode, (lam, stress) in _TRELOAR_CASES.items():
        if lam not in table.columns or stress not in table.columns:
            raise InputFileError(name, f"missing columns {lam!r}/{stress!r}", line=1)
        part = table[[lam, stress]].apply(pd.to_numeric, errors="coerce").dropna()
        frames.append(
            pd.DataFrame({"mode": mode, "stretch": part[lam], "stress_pa": part[stress] * MPA})
        )
    data = pd.concat(frames, ignore_index=True)
    metadata = {
        "source": "L.R.G. Treloar, Trans. Faraday Soc. 40 (1944) 59-70 (simcoon's table)",
        "n_points": data.groupby("mode", sort=False).size().to_dict(),
    }
    return data, metadata


def sniff_treloar(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` is Treloar's table: its first line
    starts with ``lambda_1`` and a TAB (any case, leading blanks ignored)."""
    return head.split(b"\n", 1)[0].strip().lower().startswith(b"lambda_1\t")


def read_treloar(path: str | PathLike) -> tuple[pd.DataFrame, dict]:
    """Read Treloar's (1944) table; see :func:`parse_treloar` for the columns."""
    path = Path(path)
    with open_regular(path) as f:
        data, metadata = parse_treloar(f, name=str(path))
    metadata["path"] = str(path)
    return data, metadata
