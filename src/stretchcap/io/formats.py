"""The registry of lab-file formats: each format with its kind, its reader and its sniff.

Like the capacitance models (:mod:`stretchcap.capacitance.registry`), a format is a public
reader ``read_x(path, **options) -> (DataFrame, metadata)`` plus a registration:
:func:`register_format` is the one way into :data:`FORMATS`, for the built-in formats (at
the end of this module) as for a user's. An entry names

- its **kind** (:data:`KINDS`): what its table holds and who reads it — a ``tensile`` log
  and an ``lcr`` log are a sample's two files, a ``bench`` table is a capacitance-length
  table without a clock (``stretchcap cycles``, ``calibrate``), ``material`` data a
  material test for ``stretchcap fit-material``;
- its **sniff**, ``sniff(head) -> bool`` on the file's first bytes (:func:`file_head`): the
  cheap look with which ``init``'s scan (:func:`stretchcap.io.scan.classify`) and the
  dispatch (:func:`read_lab_file`) recognise a file when no format is named. A built-in sniff
  says False only for a file its reader would refuse, so a file a reader reads is always
  recognised as its format;
- what the sniff looks for and a description, for messages and the docs' table
  (:func:`formats_table`, in ``docs/lab-files.md``).

Adding a format is one reader module plus one :func:`register_format` call. The readers
keep their own names (``read_bluehill``, ``read_e4980``, ...: documented API); the callers
that read a sample's files, a cycle file or fit data go through :func:`read_tensile`,
:func:`read_lcr` and :func:`read_lab_file` and name no reader. A registration holds in the
process that made it: where samples are analysed in other processes (``analyze --workers``,
``--scheduler``), make it at the import of a module those processes import too.
"""

from __future__ import annotations

import inspect
import os
import re
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import pandas as pd

from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import file_head
from stretchcap.io.bluehill import read_bluehill, sniff_bluehill
from stretchcap.io.lcr import read_e4980, read_stretchsense, sniff_e4980, sniff_stretchsense
from stretchcap.io.lcr_columns import LcrFormat
from stretchcap.io.mts import read_mts, sniff_mts
from stretchcap.io.readings import read_uniaxial, sniff_uniaxial
from stretchcap.io.shimadzu import read_trapezium, sniff_trapezium
from stretchcap.io.srmd import read_srmd, read_treloar, sniff_srmd, sniff_treloar
from stretchcap.io.tensile_layout import TensileFormat, read_tensile_table, sniff_tensile_table
from stretchcap.io.zwick import read_testxpert2, read_testxpert3, sniff_testxpert2, sniff_testxpert3

__all__ = [
    "KINDS",
    "FileFormat",
    "FORMATS",
    "register_format",
    "formats_of",
    "file_head",
    "recognise",
    "read_lab_file",
    "read_tensile",
    "read_lcr",
    "formats_table",
]

KINDS: dict[str, str] = {
    "tensile": "a tensile log",
    "lcr": "an LCR log",
    "bench": "a bench table",
    "material": "material test data",
}
"""The kinds of lab file, each with how messages name a file of it. What each holds (the
glossary columns its readers return):

- ``tensile``: a tensile tester's log on its own clock, ``time_s``, ``extension_m`` (and
  ``load_n``, ``strain``, ``stress_pa``, ...): a sample's ``tensile`` file;
- ``lcr``: an LCR meter's log on the host clock, ``time_s``, ``capacitance_f`` (and
  ``dissipation``, ...): a sample's ``lcr`` file;
- ``bench``: capacitance at set lengths without a clock, ``trial``, ``direction``,
  ``step``, ``length_m``, ``capacitance_f``;
- ``material``: stress against strain (``strain``, ``stress_pa``) or, by loading
  ``mode``, against stretch (``stretch``): what ``fit-material`` fits.
"""

_NAME = re.compile(r"^[a-z][a-z0-9]*(-[a-z0-9]+)*$")

Reader = Callable[..., tuple[pd.DataFrame, dict[str, Any]]]


@dataclass(frozen=True)
class FileFormat:
    """A registered lab-file format (built by :func:`register_format`).

    Attributes
    ----------
    name : str
        The format's name (``"bluehill"``): lower case, words joined by ``-``.
    kind : str
        One of :data:`KINDS`.
    reader : callable
        ``reader(path, **options)`` → ``(DataFrame, metadata)``.
    sniff : callable
        ``sniff(head)`` → bool, on the file's first bytes (:func:`file_head`).
    description : str
        What files it reads, in one line (the docs' table).
    recognised : str
        What the sniff looks for, in a few words (the docs' table, and the error for a file
        no format recognises).
    label : str
        How ``init``'s comments name a file of it (``"a Bluehill tensile log"``).
    options : tuple of str or None
        The keywords the reader takes after the path, read from its signature (None: it
        takes ``**options``, any keyword).
    """

    name: str
    kind: str
    reader: Reader
    sniff: Callable[[bytes], bool]
    description: str
    recognised: str
    label: str
    options: tuple[str, ...] | None

    @property
    def reads_descriptions(self) -> bool:
        """Whether the reader takes a layout description (``fmt=``, a manifest
        ``[formats.NAME]`` table, :class:`~stretchcap.io.lcr_columns.LcrFormat`)."""
        return self.options is None or "fmt" in self.options

    def read(self, path: str | os.PathLike, **options: Any) -> tuple[pd.DataFrame, dict[str, Any]]:
        """Read ``path`` with this format's reader; the metadata gains ``format`` (the name).

        Options whose value is None are left out (a reader's defaults are None: "not
        given"); an option the reader does not take is refused, naming those it takes.
        """
        given = {k: v for k, v in options.items() if v is not None}
        unknown = sorted(set(given) - set(self.options if self.options is not None else given))
        if unknown:
            takes = ", ".join(self.options or ()) or "none"
            raise StretchcapError(
                f"format {self.name!r} takes no option {', '.join(unknown)} (its options: {takes})"
            )
        data, metadata = self.reader(path, **given)
        return data, {**metadata, "format": self.name}


FORMATS: dict[str, FileFormat] = {}
"""The registered formats by name, in registration order."""


def register_format(
    name: str,
    kind: str,
    reader: Reader,
    sniff: Callable[[bytes], bool],
    description: str,
    *,
    recognised: str,
    label: str | None = None,
) -> FileFormat:
    """Register a lab-file format: its reader and how to recognise its files.

    After registration the dispatch (:func:`read_lab_file`, :func:`read_tensile`,
    :func:`read_lcr`), ``init``'s scan, ``check``, ``analyze`` and the docs' table know it:
    a file its sniff recognises is read by its reader wherever a file of its kind is read.

    Parameters
    ----------
    name : str
        The format's name, lower case, words joined by ``-`` (``"bluehill"``,
        ``"my-lab-csv"``); a name already registered is refused (choose another).
    kind : str
        One of :data:`KINDS`; its reader returns that kind's glossary columns in SI.
    reader : callable
        ``reader(path, **options)`` → ``(pandas.DataFrame, dict)``, raising
        :class:`~stretchcap.errors.StretchcapError` (an
        :class:`~stretchcap.errors.InputFileError` naming the file and line) for a file it
        cannot read. Its first parameter is the path; the keywords after it are the options
        callers may pass.
    sniff : callable
        ``sniff(head)`` → bool: whether a file whose first bytes are ``head`` (64 KiB and
        one byte, or all of a shorter file: :func:`file_head`) may be of this format. Cheap and never raising; say False only where the reader surely refuses the
        file (a file recognised but unreadable moves on to the next format that recognises
        it, one refused is never read by this format unless named).
    description : str
        What files it reads, in one line.
    recognised : keyword, str
        What the sniff looks for, in a few words.
    label : keyword, str, optional
        How ``init``'s comments name a file of it (default the kind's words and the name,
        ``"a tensile log (my-lab-csv)"``).

    Returns
    -------
    FileFormat
        The registered entry, also in :data:`FORMATS`.

    Raises
    ------
    StretchcapError
        When ``name`` is taken or not a plain lower-case name, ``kind`` is unknown,
        ``reader`` or ``sniff`` is not callable, ``reader`` takes no path, ``sniff`` of an
        empty head raises or returns no bool, or a text is empty.

    Examples
    --------
    >>> from stretchcap.io.formats import register_format
    >>> def read_toy(path):
    ...     ...  # the DataFrame (time_s, extension_m, load_n) and its metadata
    >>> spec = register_format(
    ...     "toy", "tensile", read_toy, lambda head: head.startswith(b"TOY"),
    ...     "our lab's toy tensile log", recognised="starts with TOY",
    ... )  # doctest: +SKIP
    """
    where = _check_entry(name, kind, reader, sniff, description, recognised)
    options = _options(where, reader)
    spec = FileFormat(
        name,
        kind,
        reader,
        sniff,
        description.strip(),
        recognised.strip(),
        label or f"{KINDS[kind]} ({name})",
        options,
    )
    FORMATS[name] = spec
    return spec


def _check_entry(
    name: str,
    kind: str,
    reader: Reader,
    sniff: Callable[[bytes], bool],
    description: str,
    recognised: str,
) -> str:
    """The checks of :func:`register_format` but the reader's options; its name in errors."""
    where = f"register_format({name!r})"
    if not isinstance(name, str) or not _NAME.match(name):
        raise StretchcapError(
            f"register_format: name = {name!r} must be lower case, words joined by '-'"
        )
    if name in FORMATS:
        raise StretchcapError(
            f"register_format: a format named {name!r} is already registered; choose another name"
        )
    if kind not in KINDS:
        raise StretchcapError(f"{where}: invalid kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    for what, value in (("reader", reader), ("sniff", sniff)):
        if not callable(value):
            raise StretchcapError(f"{where}: {what} = {value!r} is not callable")
    for what, text in (("description", description), ("recognised", recognised)):
        if not isinstance(text, str) or not text.strip():
            raise StretchcapError(f"{where}: {what} must be a non-empty string")
    try:
        empty = sniff(b"")
    except Exception as exc:  # any failure of a sniff is refused here, not met at a read
        raise StretchcapError(f"{where}: sniff(b'') raised {type(exc).__name__}: {exc}") from None
    if not isinstance(empty, bool):
        raise StretchcapError(f"{where}: sniff(b'') returned {empty!r}, not a bool")
    return where


def _options(where: str, reader: Reader) -> tuple[str, ...] | None:
    """The keywords ``reader`` takes after its path (None: any); a reader that takes no
    path is refused."""
    try:
        params = list(inspect.signature(reader).parameters.values())
    except (TypeError, ValueError):  # no signature to read (a builtin): any keyword
        return None
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    if not params or params[0].kind not in (*positional, inspect.Parameter.VAR_POSITIONAL):
        raise StretchcapError(f"{where}: reader takes no path (reader(path, **options))")
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params[1:] if p.kind in keyword)


def formats_of(kind: str) -> list[FileFormat]:
    """The registered formats of one kind, in registration order."""
    _check_kind(kind)
    return [f for f in FORMATS.values() if f.kind == kind]


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise StretchcapError(f"invalid kind selection {kind!r}; valid kinds: {', '.join(KINDS)}")


def recognise(path: str | os.PathLike, kind: str, head: bytes | None = None) -> list[FileFormat]:
    """The formats of ``kind`` whose sniff recognises the file, in registration order.

    Parameters
    ----------
    path : path-like
    kind : str
        One of :data:`KINDS`.
    head : bytes, optional
        The file's :func:`file_head`, when the caller has it already.

    Raises
    ------
    InputFileError
        The file cannot be read.
    """
    formats = formats_of(kind)
    head = file_head(path) if head is None else head
    return [f for f in formats if f.sniff(head)]


def read_lab_file(
    path: str | os.PathLike, kind: str, fmt: str | Any | None = None, **options: Any
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a lab file of ``kind``, dispatched by format.

    Parameters
    ----------
    path : path-like
        The file.
    kind : str
        One of :data:`KINDS`.
    fmt : str or description, optional
        A registered format's name (read by it, unsniffed); or a description of the file's
        layout, such as the :class:`~stretchcap.io.lcr_columns.LcrFormat` of a manifest
        ``[formats.NAME]`` table (read by the format the description names as its
        ``reader``, else the first format of ``kind`` whose reader takes ``fmt=``). Without it the file is recognised: the formats whose sniff accepts its
        head are tried in registration order and the first that reads it wins (with one,
        its error is the error).
    **options
        Passed to the reader; those that are None are left out.

    Returns
    -------
    data : pandas.DataFrame
        The reader's table.
    metadata : dict
        The reader's metadata, plus ``format`` (the name of the format that read it).

    Raises
    ------
    InputFileError
        The file cannot be read, no format of ``kind`` recognises it (naming the formats
        tried and what each looks for), or the format's reader refuses it.
    StretchcapError
        An unknown kind or format name, a format of another kind, an option the reader does
        not take.
    """
    if isinstance(fmt, str):
        return _named(fmt, kind).read(path, **options)
    if fmt is not None:
        takers = [f for f in formats_of(kind) if f.reads_descriptions]
        own = getattr(fmt, "reader", None)
        spec = next((f for f in takers if f.name == own), takers[0] if takers else None)
        if spec is None:
            raise StretchcapError(
                f"no {kind} format reads a layout description ({type(fmt).__name__}); "
                f"name one of: {', '.join(f.name for f in formats_of(kind)) or 'none'}"
            )
        return spec.read(path, fmt=fmt, **options)
    candidates = recognise(path, kind)
    if not candidates:
        raise _unrecognised(path, kind)
    if len(candidates) == 1:
        return candidates[0].read(path, **options)
    failed: list[tuple[FileFormat, Exception]] = []
    for spec in candidates:
        with warnings.catch_warnings(record=True) as caught:  # a reader that fails leaves no
            warnings.simplefilter("always")  # warning behind; the one that reads gets its own
            try:
                out = spec.read(path, **options)
            except (StretchcapError, OSError, UnicodeError) as exc:
                failed.append((spec, exc))
                continue
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return out
    raise _refused(path, failed)


def _refused(path: str | os.PathLike, failed: list[tuple[FileFormat, Exception]]) -> InputFileError:
    """One line for a file that every format recognising it refuses: what the first (the
    most particular, in registration order) recognised it as and why it refused, with what
    to set, and the formats that refused it for another reason; each format's reason is an
    exception note (``stretchcap --verbose`` prints them)."""
    spec, first = failed[0]
    reason = first.reason if isinstance(first, InputFileError) else str(first)
    line = first.line if isinstance(first, InputFileError) else None
    others = ", ".join(s.name for s, exc in failed[1:] if _reason(exc) != _reason(first))
    tail = f" (refused as {others} too: --verbose says why)" if others else ""
    err = InputFileError(path, f"{spec.label}, not read: {reason}{tail}", line)
    for s, exc in failed:
        err.add_note(f"as {s.name}: {_reason(exc)}")
    return err


def _reason(exc: Exception) -> str:
    """An error's cause without the file's name (it is said once)."""
    if isinstance(exc, InputFileError):
        return exc.reason if exc.line is None else f"line {exc.line}: {exc.reason}"
    return str(exc)


def _named(name: str, kind: str) -> FileFormat:
    """The registered format ``name``, refused unless it is of ``kind``."""
    _check_kind(kind)
    if name not in FORMATS or FORMATS[name].kind != kind:
        valid = ", ".join(f.name for f in formats_of(kind)) or "none"
        other = f" ({name!r} reads {KINDS[FORMATS[name].kind]})" if name in FORMATS else ""
        raise StretchcapError(
            f"invalid {kind} format selection {name!r}{other}; valid names: {valid}"
        )
    return FORMATS[name]


_DESCRIBE = {
    "tensile": "describe it in a `[formats.NAME]` table and set the sample's "
    '`tensile_format = "NAME"`',
    "lcr": 'describe it in a `[formats.NAME]` table and set the sample\'s `lcr_format = "NAME"`',
}
"""What a refusal of an unrecognised sample's file tells the user to set (the table's keys
are in ``docs/manifest.md``)."""


def _unrecognised(path: str | os.PathLike, kind: str) -> InputFileError:
    tried = "; ".join(f"{f.name}: {f.recognised}" for f in formats_of(kind))
    what = _DESCRIBE.get(kind, "give its format by name")
    return InputFileError(
        path,
        f"not {KINDS[kind]} of a format stretchcap reads: {what} (no {kind} format recognises "
        f"it: tried {tried or 'none: none is registered'}), or register a reader for it "
        "(stretchcap.io.formats.register_format)",
    )


def read_tensile(
    path: str | os.PathLike, fmt: str | TensileFormat | None = None, **options: Any
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a tensile log (a sample's ``tensile`` file), dispatched by format.

    :func:`read_lab_file` of kind ``tensile``: ``fmt`` names a registered format, or is the
    sample's ``[formats.NAME]`` description
    (:class:`~stretchcap.io.tensile_layout.TensileFormat`, read by
    :func:`~stretchcap.io.tensile_layout.read_tensile_table`), or the file is recognised (an
    Instron Bluehill raw-data CSV: :func:`~stretchcap.io.read_bluehill`, with ``units`` and
    ``encoding`` as its options; a testXpert II or III export, a Trapezium X CSV, a table
    naming its columns).

    Returns
    -------
    data : pandas.DataFrame
        ``time_s`` [s], ``extension_m`` [m] and what else the log holds (``load_n``,
        ``strain``, ``stress_pa``, ...), SI.
    metadata : dict
        The reader's, plus ``format``.
    """
    return read_lab_file(path, "tensile", fmt, **options)


def read_lcr(
    path: str | os.PathLike, fmt: str | LcrFormat | None = None, **options: Any
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read an LCR log (a sample's ``lcr`` file), dispatched by format.

    :func:`read_lab_file` of kind ``lcr``: ``fmt`` names a registered format, or is the
    sample's ``[formats.NAME]`` description (:class:`~stretchcap.io.lcr_columns.LcrFormat`,
    read by :func:`~stretchcap.io.read_e4980`), or the file is recognised. Options such as
    ``interval_s``, ``function`` and ``encoding`` go to the reader.

    Returns
    -------
    data : pandas.DataFrame
        ``time_s`` [s] (where the log has times or an interval is known),
        ``capacitance_f`` [F] and what else the log holds, SI.
    metadata : dict
        The reader's, plus ``format``.
    """
    return read_lab_file(path, "lcr", fmt, **options)


def formats_table(formats: Mapping[str, FileFormat] | None = None) -> str:
    """The registered formats as a Markdown table (MyST): name, kind, reader, what the sniff
    looks for, description. ``docs/lab-files.md`` shows it (``docs/conf.py`` fills it in at
    build time)."""
    rows = [
        "| format | kind | reader | recognised by | reads |",
        "| --- | --- | --- | --- | --- |",
    ]
    for f in (FORMATS if formats is None else formats).values():
        reader = f"{getattr(f.reader, '__module__', '')}.{getattr(f.reader, '__qualname__', '')}"
        cells = (f"`{f.name}`", f.kind, f"{{func}}`{reader.strip('.')}`", f.recognised,
                 f.description)  # fmt: skip
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows) + "\n"


# ---------------------------------------------------------------------------------------------
# the built-in formats: tensile and LCR logs first (init's scan tries them in this order)

register_format(
    "bluehill",
    "tensile",
    read_bluehill,
    sniff_bluehill,
    "Instron Bluehill raw-data CSV (Bluehill 2/3 and Universal): any language, delimiter, "
    "decimal mark and encoding; an optional results block and unit row",
    recognised="a time and an extension column named in its first 300 lines",
    label="a Bluehill tensile log",
)
register_format(
    "testxpert2",
    "tensile",
    read_testxpert2,
    sniff_testxpert2,
    "ZwickRoell testXpert II ASCII export: TAB, decimal comma, German or English channel "
    "names (Prüfzeit, Standardkraft, Standardweg), a bare units row",
    recognised="a TAB-separated header naming testXpert channels (Standardkraft, Prüfzeit, ...)",
    label="a testXpert II tensile log",
)
register_format(
    "testxpert3",
    "tensile",
    read_testxpert3,
    sniff_testxpert3,
    "ZwickRoell testXpert III export: ';', e-notation with a decimal comma, a units row; the "
    "crosshead's absolute position is not taken as the extension",
    recognised="a ';'-separated header naming testXpert channels (Standardkraft, Prüfzeit, ...)",
    label="a testXpert III tensile log",
)
register_format(
    "trapezium",
    "tensile",
    read_trapezium,
    sniff_trapezium,
    "Shimadzu Trapezium X raw-data CSV (block layout: conditions, then per specimen names, "
    "units and values), English or Japanese (UTF-8 or Shift-JIS); the first block is read",
    recognised="a header naming Trapezium channels (試験力, 変位, ストローク, Stroke)",
    label="a Trapezium X tensile log",
)
register_format(
    "mts",
    "tensile",
    read_mts,
    sniff_mts,
    "MTS TestSuite timed-data export: 'Key: value' lines, TAB-separated channel names "
    "(Crosshead, Load, Time; Ch 1 Displacement, Ch 1 Force, Running Time), a bare units row; "
    "the extension counted from the first reading",
    recognised="a TAB-separated row of channel names, one a time, under a 'Test Run:' line",
    label="an MTS TestSuite tensile log",
)
register_format(
    "tensile-table",
    "tensile",
    read_tensile_table,
    sniff_tensile_table,
    "a delimited table naming a time and an extension column (any of the vendors' words), "
    "optionally a units row; or as a [formats.NAME] table describes it",
    recognised="a row naming a time and an extension or position column in its first 300 lines",
    label="a tensile table",
)
register_format(
    "e4980",
    "lcr",
    read_e4980,
    sniff_e4980,
    "Keysight E4980A/AL records (DATA A, DATA B, STATUS), or a table with a header or a "
    "[formats.NAME] description (a host script's or LabVIEW's log)",
    recognised="text with a number in its first 60 lines (no NUL byte)",
    label="an LCR log",
)
register_format(
    "stretchsense",
    "bench",
    read_stretchsense,
    sniff_stretchsense,
    "StretchSense bench calibration table: per set length of a trial, length and capacitance "
    "on the loading and the unloading pass",
    recognised="a header of 5 fields: trial, then length, capacitance, length, capacitance units",
    label="a StretchSense bench table",
)
register_format(
    "treloar",
    "material",
    read_treloar,
    sniff_treloar,
    "Treloar's (1944) uniaxial, pure-shear and equibiaxial table (simcoon's TAB file)",
    recognised="a first line starting lambda_1 and a TAB",
)
register_format(
    "srmd",
    "material",
    read_srmd,
    sniff_srmd,
    "Soft Robotics Materials Database pull-to-failure file (17 metadata lines, ';')",
    recognised="starts with PARAMETER",
)
register_format(
    "csv",
    "material",
    read_uniaxial,
    sniff_uniaxial,
    "plain uniaxial CSV: strain (engineering, fraction), stress_mpa (nominal) and optionally "
    "lateral_strain",
    recognised="a first line naming strain and stress_mpa",
)
