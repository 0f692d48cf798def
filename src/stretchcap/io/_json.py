"""Our JSON files (the model file, ``results.json``): their value, read with a bound on
their nesting, and their schema version.

Not public API. Every function here raises :class:`~stretchcap.errors.InputFileError`
naming the file.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterator
from functools import partial
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap._files import long_number_at
from stretchcap.errors import InputFileError
from stretchcap.io._text import quote, read_text


def load_json(path: str | os.PathLike, max_depth: int = paper.MAX_JSON_DEPTH) -> Any:
    """The JSON value of a UTF-8 file; a nesting deeper than ``max_depth`` is refused
    (found by a scan that does not recurse) before the parser sees it, and so is an object
    that holds a key twice (which of the two would count is the parser's choice) and an
    integer of more digits than Python converts (naming its key and line)."""
    import json

    text = read_text(path, "utf-8")
    depth = _json_depth(text)
    if depth > max_depth:
        raise InputFileError(
            path, f"nested {depth} deep (at most {max_depth}): not a file we wrote"
        )
    long: list[_LongInteger] = []
    try:
        value = json.loads(
            text, object_pairs_hook=_unique_keys, parse_int=partial(_integer, found=long)
        )
    except _DuplicateKey as exc:
        raise InputFileError(
            path, f"key {quote(exc.key)} appears twice in one object: not a file we wrote"
        ) from None
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"not JSON: {exc.msg}", line=exc.lineno) from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise InputFileError(path, "nested too deep") from None
    if long:  # named as the manifest's reader names it: its key, its line
        key = next(where for where, item in json_leaves(value) if item is long[0])
        raise InputFileError(
            path,
            (f"{key} = " if key else "") + f"an integer of more than "
            f"{sys.get_int_max_str_digits()} digits: not a file we wrote",
            line=long_number_at(text)[0],
        )
    return value


class _LongInteger:
    """An integer past Python's int-str conversion limit, read in place of its value."""


def _integer(text: str, found: list[_LongInteger]) -> int | _LongInteger:
    """The JSON integer ``text``, or a :class:`_LongInteger` (appended to ``found``) for one
    of more digits than Python converts, so that its key can be named."""
    try:
        return int(text)
    except ValueError:
        found.append(_LongInteger())
        return found[-1]


def json_leaves(value: Any) -> Iterator[tuple[str, Any]]:
    """(key path, value) of each value of ``value`` that is not an object or a list, in the
    file's order, the path as the schemas' messages name keys (``a.b[2].c``; "" at the top);
    walked without recursion."""
    todo: list[tuple[str, Any]] = [("", value)]
    while todo:
        where, node = todo.pop()
        if isinstance(node, dict):
            todo.extend((f"{where}.{k}" if where else str(k), v) for k, v in reversed(node.items()))
        elif isinstance(node, list):
            todo.extend((f"{where}[{i}]", v) for i, v in reversed(list(enumerate(node))))
        else:
            yield where, node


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
