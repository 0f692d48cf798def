"""The one writer of ``experiment.toml``: new manifests, designs and samples added or updated.

Every command that writes or appends to a manifest goes through this module, so that the
comments a user (or ``stretchcap init``) wrote stay where they are: the file is edited with
`tomlkit <https://tomlkit.readthedocs.io>`_, which keeps comments and layout, and written
atomically (:func:`stretchcap._output.write_text_atomic`), so a reader never sees half a
manifest. What is written is read back with :func:`stretchcap.io.parse_manifest` (files not
checked) before it replaces anything: a writer never leaves a manifest the reader refuses.

Designs travel between files as ``design.toml`` fragments (``stretchcap design --out``):
:func:`design_block` writes one, its prediction as a ``[designs.NAME.prediction]``
table, and :func:`add_designs` copies the designs of such a fragment (or of another
manifest) into an experiment, the prediction's ``stack`` path re-rooted at the experiment.

A value may carry a comment: pass :class:`Entry` (``Entry(15.0, "default (ours)")``) instead of
the bare value. A key whose value is None is written as a commented-out line (``# key = ?``)
with its comment, for an optional setting the user may fill in; an :class:`Entry` with
``commented=True`` is written commented out with its value (``# bootstrap = 200``), a default
shown but not set.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stretchcap._output import write_text_atomic
from stretchcap.errors import StretchcapError
from stretchcap.io._common import check_name, read_text
from stretchcap.io.manifest import _toml, manifest_path

__all__ = [
    "Entry",
    "new_manifest",
    "write_manifest",
    "set_design",
    "set_sample",
    "design_block",
    "add_designs",
    "TODO",
]

#: The mark of a value the user must confirm (a placeholder or a guess).
TODO = "TODO confirm"


@dataclass(frozen=True)
class Entry:
    """A manifest value with its trailing comment (None: the key is written commented out;
    ``commented``: written commented out with its value, a default shown but not set)."""

    value: Any
    comment: str = ""
    commented: bool = False


def _one_line(text: str) -> str:
    """A comment's text on one line: a control character (a newline from a file name, say)
    is written escaped, so a comment can never end early and add TOML of its own."""
    return "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)


def _comment(tomlkit: Any, text: str) -> Any:
    return tomlkit.comment(_one_line(text))


def _table(fields: Mapping[str, Any], tomlkit: Any, intro: str = "") -> Any:
    table = tomlkit.table()
    if intro:
        table.add(_comment(tomlkit, intro))
    for key, raw in fields.items():
        entry = raw if isinstance(raw, Entry) else Entry(raw)
        if entry.value is None or entry.commented:
            shown = "?" if entry.value is None else tomlkit.item(entry.value).as_string()
            text = f"{key} = {shown}" + (f"  # {entry.comment}" if entry.comment else "")
            table.add(_comment(tomlkit, text))
            continue
        item = tomlkit.item(entry.value)
        if entry.comment:
            item.comment(_one_line(entry.comment))
        table.add(key, item)
    return table


def _tomlkit() -> Any:
    import tomlkit

    return tomlkit


def new_manifest(
    name: str,
    designs: Mapping[str, Mapping[str, Any]],
    samples: Sequence[Mapping[str, Any]],
    camera: Mapping[str, Any] | None = None,
    header: Sequence[str] = (),
    footer: Sequence[str] = (),
    analysis: Mapping[str, Any] | None = None,
    formats: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """The text of a new manifest (schema of ``docs/manifest.md``).

    Parameters
    ----------
    name : str
        The campaign's name.
    designs : mapping
        Design name → its keys (``length_mm`` … in mm), values bare or :class:`Entry`.
    samples : sequence of mapping
        Each sample's keys (``id``, ``design``, ``view``, ``l0_mm`` [mm], the files).
    camera : mapping, optional
        The ``[camera]`` table (``px_per_mm``); an :class:`Entry` of None comments it out.
    header, footer : sequence of str
        Comment lines written at the top and at the end (without ``#``).
    analysis : mapping, optional
        The ``[analysis]`` table (:mod:`stretchcap.io.analysis_table`), values bare or
        :class:`Entry` (``commented=True`` shows a default without setting it).
    formats : mapping, optional
        ``[formats.NAME]`` tables (how a lab's logs are read), NAME → its keys.

    Returns
    -------
    str
        The TOML text.
    """
    from stretchcap.io.manifest import SCHEMA_VERSION

    for key in designs:
        check_name(key, "design")
    for fields in samples:
        raw = fields.get("id")
        check_name(raw.value if isinstance(raw, Entry) else raw, "id")
    tomlkit = _tomlkit()
    doc = tomlkit.document()
    for line in header:
        doc.add(_comment(tomlkit, line))
    doc.add("schema_version", SCHEMA_VERSION)
    doc.add("name", name)
    if camera:
        doc.add("camera", _table(camera, tomlkit))
    if analysis:
        intro = "every default, commented out: uncomment a key to set it (analyze's options override it)"
        doc.add("analysis", _table(analysis, tomlkit, intro))
    design_tables = tomlkit.table(is_super_table=True)
    for key, fields in designs.items():
        design_tables.add(key, _table(fields, tomlkit))
    doc.add("designs", design_tables)
    array = tomlkit.aot()
    for fields in samples:
        array.append(_table(fields, tomlkit))
    doc.add("samples", array)
    if formats:
        tables = tomlkit.table(is_super_table=True)
        for key, fields in formats.items():
            tables.add(key, _table(fields, tomlkit))
        doc.add("formats", tables)
    for line in footer:
        doc.add(_comment(tomlkit, line))
    return tomlkit.dumps(doc)


def _checked(text: str, path: Path) -> str:
    """``text`` when the manifest reader accepts it (files not checked), else the error."""
    from stretchcap.io.manifest import parse_manifest

    parse_manifest(text, root=path.parent, check_files=False, allow_outside=True)
    return text


def write_manifest(path: str | os.PathLike, text: str, force: bool = False) -> Path:
    """Write a manifest's text atomically, after checking that the reader accepts it.

    Parameters
    ----------
    path : path-like
        ``experiment.toml`` or the folder to write it in.
    text : str
        The TOML (:func:`new_manifest`).
    force : bool
        Replace an existing manifest; refused otherwise.

    Returns
    -------
    pathlib.Path
        The manifest's path.

    Raises
    ------
    StretchcapError
        The manifest exists and ``force`` is False, or the reader refuses the text.
    """
    path = manifest_path(path)
    if path.exists() and not force:
        raise StretchcapError(f"{path}: exists; pass --force (force=True) to replace it")
    write_text_atomic(path, _checked(text, path))
    return path


def _edit(path: str | os.PathLike) -> tuple[Path, Any, Any]:
    path = manifest_path(path)
    tomlkit = _tomlkit()
    text = read_text(path)  # bounded: a regular file, size-capped; InputFileError otherwise
    try:
        doc = tomlkit.parse(text)
    except tomlkit.exceptions.ParseError as exc:
        raise StretchcapError(f"{path}: TOML syntax: {exc}") from None
    except ValueError:  # an integer of more digits than Python converts
        _toml(text, str(path))  # names it as the reader does
        raise
    return path, doc, tomlkit


def set_design(
    path: str | os.PathLike, name: str, fields: Mapping[str, Any], remove: Sequence[str] = ()
) -> Path:
    """Add the design ``name`` to a manifest, or update the keys of an existing one.

    Keys already in the design and not in ``fields`` keep their value and comment, except
    those named in ``remove``, which are deleted.

    Returns
    -------
    pathlib.Path
        The manifest's path.
    """
    check_name(name, "design")  # before the manifest is read: nothing is touched
    path, doc, tomlkit = _edit(path)
    designs = doc.setdefault("designs", tomlkit.table(is_super_table=True))
    if name in designs:
        for key in remove:
            if key in designs[name]:
                del designs[name][key]
        for key, value in _table(fields, tomlkit).items():
            designs[name][key] = value
    else:
        designs.add(name, _table(fields, tomlkit))
    write_text_atomic(path, _checked(tomlkit.dumps(doc), path))
    return path


def set_sample(path: str | os.PathLike, fields: Mapping[str, Any]) -> Path:
    """Append a sample to a manifest, or update the keys of the sample with its ``id``.

    Returns
    -------
    pathlib.Path
        The manifest's path.

    Raises
    ------
    StretchcapError
        ``fields`` has no ``id``, or the result is a manifest the reader refuses.
    """
    raw_id = fields.get("id")
    sid = raw_id.value if isinstance(raw_id, Entry) else raw_id
    if not isinstance(sid, str):
        raise StretchcapError(f"set_sample: fields need an 'id' (got {sid!r})")
    check_name(sid, "id")
    path, doc, tomlkit = _edit(path)
    if "samples" not in doc:
        doc.add("samples", tomlkit.aot())
    samples = doc["samples"]
    match = next((s for s in samples if s.get("id") == sid), None)
    if match is None:
        samples.append(_table(fields, tomlkit))
    else:
        for key, value in _table(fields, tomlkit).items():
            match[key] = value
    write_text_atomic(path, _checked(tomlkit.dumps(doc), path))
    return path


def _checked_designs(text: str, root: Path, name: str) -> str:
    """``text`` when its designs pass the manifest reader's design checks, else the error."""
    from stretchcap.io.manifest import _designs

    doc = _toml(text, name)
    _designs(doc.get("designs") or {}, root, name, text)
    return text


def design_block(
    name: str, fields: Mapping[str, Any], header: Sequence[str] = (), root: Path | None = None
) -> str:
    """The text of a ``design.toml`` fragment: one ``[designs.NAME]`` table.

    Parameters
    ----------
    name : str
        The design's name.
    fields : mapping
        Its keys (``length_mm`` … in mm, values bare or :class:`Entry`); a ``prediction``
        mapping becomes the ``[designs.NAME.prediction]`` table (``docs/manifest.md``).
    header : sequence of str
        Comment lines at the top (without ``#``).
    root : pathlib.Path, optional
        Folder the fragment will be written in (where a prediction's ``stack`` path is
        resolved for the check); the current directory when omitted.

    Returns
    -------
    str
        The TOML text, checked as the manifest reader checks a design.
    """
    check_name(name, "design")
    tomlkit = _tomlkit()
    doc = tomlkit.document()
    for line in header:
        doc.add(_comment(tomlkit, line))
    tables = tomlkit.table(is_super_table=True)
    tables.add(name, _table(fields, tomlkit))
    doc.add("designs", tables)
    return _checked_designs(tomlkit.dumps(doc), Path(root or "."), f"designs.{name}")


def add_designs(
    path: str | os.PathLike, source: str | os.PathLike, names: Sequence[str] | None = None
) -> Path:
    """Copy designs (with their predictions) from ``source`` into the manifest ``path``.

    ``source`` is a ``design.toml`` fragment (:func:`design_block`) or another manifest. A
    prediction's ``stack`` and a ``prediction_file`` are re-rooted at ``path``'s folder, so
    they still name the same files; a design already in ``path`` has its keys updated
    (:func:`set_design`), the other of ``prediction``/``prediction_file`` removed.

    Parameters
    ----------
    path : path-like
        The experiment's ``experiment.toml`` (or its folder).
    source : path-like
        The file to copy from.
    names : sequence of str, optional
        The designs to copy; all of ``source``'s when omitted.

    Returns
    -------
    pathlib.Path
        The manifest's path.

    Raises
    ------
    StretchcapError
        ``source`` cannot be read or has no such design, or the result is refused.
    """
    source = Path(source)
    designs = _toml(read_text(source), str(source)).get("designs") or {}
    if not isinstance(designs, dict):
        raise StretchcapError(f"{source}: designs = {designs!r}: expected a table of designs")
    chosen = list(designs) if names is None else list(names)
    missing = [n for n in chosen if n not in designs]
    if missing or not chosen:
        raise StretchcapError(
            f"{source}: no design {', '.join(missing) or '(none)'} (has: {', '.join(designs)})"
        )
    target = manifest_path(path)
    for n in chosen:
        fields = _rerooted(dict(designs[n]), source.parent, target.parent)
        other = {"prediction": "prediction_file", "prediction_file": "prediction"}
        set_design(target, n, fields, [other[k] for k in other if k in fields])
    return target


def _rerooted(fields: dict[str, Any], old: Path, new: Path) -> dict[str, Any]:
    """A design's fields with its relative file paths re-rooted from ``old`` to ``new``."""

    def move(p: str) -> str:
        return Path(os.path.relpath((old / p).resolve(), new.resolve())).as_posix()

    if isinstance(fields.get("prediction_file"), str):
        fields["prediction_file"] = move(fields["prediction_file"])
    prediction = fields.get("prediction")
    if isinstance(prediction, dict) and isinstance(prediction.get("stack"), str):
        fields["prediction"] = {**prediction, "stack": move(prediction["stack"])}
    return fields
