"""Reading ``results.json`` back (for ``datasheet RESULTS`` and other consumers).

The file is written by :mod:`stretchcap.pipeline.results`; io may not import the pipeline,
so the newest version read is :data:`RESULTS_SCHEMA_VERSION` here, and a test asserts it
equals ``stretchcap.pipeline.SCHEMA_VERSION``.
"""

from __future__ import annotations

import os
from typing import Any

from stretchcap.errors import InputFileError
from stretchcap.io._common import check_schema_version, load_json

__all__ = ["RESULTS_SCHEMA_VERSION", "read_results"]

RESULTS_SCHEMA_VERSION = 3
"""Newest ``results.json`` schema this stretchcap reads (every older one is read too)."""


def read_results(path: str | os.PathLike, max_version: int = RESULTS_SCHEMA_VERSION) -> Any:
    """The JSON object of a ``results.json``, its ``schema_version`` checked.

    Parameters
    ----------
    path : path-like
        The file.
    max_version : int
        Newest schema version accepted.

    Returns
    -------
    dict
        The file's object as written (units as in the file: pF, fractions).

    Raises
    ------
    InputFileError
        Not UTF-8 JSON, nested deeper than :data:`stretchcap.paper.MAX_JSON_DEPTH`, not an
        object, no ``schema_version``, or one newer than ``max_version``.
    """
    data = load_json(path)
    if not isinstance(data, dict):
        raise InputFileError(path, f"expected a JSON object, found {type(data).__name__}")
    if "schema_version" not in data:
        raise InputFileError(path, "no schema_version: not a stretchcap results.json")
    check_schema_version(data["schema_version"], max_version, path, "results.json")
    return data
