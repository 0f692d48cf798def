"""Our JSON files (the model file, ``results.json``): their value, read with a bound on
their nesting, and their schema version.

Not public API. Every function here raises :class:`~stretchcap.errors.InputFileError`
naming the file.
"""

from __future__ import annotations

import os
import re
import sys
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap.errors import InputFileError
from stretchcap.io._text import quote, read_text


def load_json(path: str | os.PathLike, max_depth: int = paper.MAX_JSON_DEPTH) -> Any:
    """The JSON value of a UTF-8 file; a nesting deeper than ``max_depth`` is refused
    (found by a scan that does not recurse) before the parser sees it, and so is an object
    that holds a key twice (which of the two would count is the parser's choice)."""
    import json

    text = read_text(path, "utf-8")
    depth = _json_depth(text)
    if depth > max_depth:
        raise InputFileError(
            path, f"nested {depth} deep (at most {max_depth}): not a file we wrote"
        )
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKey as exc:
        raise InputFileError(
            path, f"key {quote(exc.key)} appears twice in one object: not a file we wrote"
        ) from None
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"not JSON: {exc.msg}", line=exc.lineno) from None
    except ValueError:  # an integer past Python's int-str conversion limit
        raise InputFileError(
            path,
            f"an integer of more than {sys.get_int_max_str_digits()} digits: not a file we wrote",
        ) from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise InputFileError(path, "nested too deep") from None


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """The object of ``pairs``; a key given twice raises :class:`_DuplicateKey`."""
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _DuplicateKey(key)
            seen.add(key)
    return out


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"?', re.DOTALL)
"""A JSON string with its escapes (an unterminated one runs to the end of the text)."""


def _json_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` outside strings (strings' escapes honoured): the
    strings cut out by one regular expression, the brackets counted by a cumulative sum."""
    rest = np.frombuffer(_JSON_STRING.sub("", text).encode("utf-8", "replace"), np.uint8)
    step = np.zeros(rest.shape, np.int32)
    step[(rest == ord("[")) | (rest == ord("{"))] = 1
    step[(rest == ord("]")) | (rest == ord("}"))] = -1
    return int(np.cumsum(step).max(initial=0))


def check_schema_version(version: Any, newest: int, source: object, what: str) -> int:
    """``version`` as an integer 1 … ``newest``: a newer one (or not an integer) is refused,
    naming the file; every older one is read."""
    if isinstance(version, bool) or not isinstance(version, int):
        raise InputFileError(source, f"schema_version {quote(version)}: expected an integer")
    if version > newest:
        raise InputFileError(
            source,
            f"schema_version {version}: this {what} was written by a newer stretchcap "
            f"(this one reads versions 1 to {newest}); upgrade stretchcap",
        )
    if version < 1:
        raise InputFileError(source, f"schema_version {version}: expected 1 to {newest}")
    return version
