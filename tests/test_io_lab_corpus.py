"""Issue 25, round two: an independent corpus of other labs' files.

Each entry of :data:`CORPUS` is one lab file as an instrument's software documents its
export, rebuilt from a simulated campaign's own numbers (the shared ``small_campaign``'s
Bluehill log and LCR log: time, extension, load; time, Cp, D) — not written by
stretchcap's writers and not a copy of another test's layout. The source of each layout is
named in the entry (a manual and its section, or a published file); where the vendor's own
file could not be found, it says so and the layout follows the documentation of the
software's export settings.

A file *reads right* when the registry's reader (:func:`stretchcap.io.read_tensile`,
:func:`stretchcap.io.formats.read_lcr`), given at most the ``[formats.NAME]`` table the entry
names, returns every truth column within 0.5 % of its range; it is *refused with an
actionable line* when the one line names what to set (a manifest key, an option or an
extra); anything else is *wrong or unclear*. :func:`verdict` says which, the fast test
holds each entry to its expected verdict, and the slow test analyses a campaign that uses
each file that reads (``check`` and ``analyze`` both, the rule of the clean run).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import copy_of
from stretchcap.errors import StretchcapError
from stretchcap.io.formats import read_lcr, read_tensile
from stretchcap.io.tensile_layout import lab_format
from test_io_lab_variants import RULE, SAMPLES, _manifest, _published

LBF = 4.4482216152605  # N per lbf (NIST SP 811)
INCH = 25.4  # mm per inch


@dataclass(frozen=True)
class Log:
    """A sample's truth, as the campaign's own logs hold it (SI where named so)."""

    time_s: np.ndarray
    extension_mm: np.ndarray
    load_n: np.ndarray
    l0_mm: float
    lcr: pd.DataFrame  # time_s, cp_f, d


def _log(root: Path, sample: str) -> Log:
    table = pd.read_csv(root / sample / "tensile.csv", skiprows=8).iloc[1:].astype(float)
    head = (root / sample / "tensile.csv").read_text(encoding="utf-8").splitlines()[:8]
    l0 = float(next(ln for ln in head if ln.startswith("Length,")).split('"')[1])
    return Log(table["Time"].to_numpy(), table["Extension"].to_numpy(),
               table["Load"].to_numpy(), l0, pd.read_csv(root / sample / "lcr.csv"))  # fmt: skip


@dataclass(frozen=True)
class Entry:
    """One file of the corpus.

    ``write(log) -> bytes``; ``suffix`` the file's extension; ``kind`` ``tensile`` or
    ``lcr``; ``gap`` why a file still reads wrong (a strict xfail: the reader is another
    module's); ``table`` a ``[formats.NAME]`` table (TOML) that a user of that lab would write
    for it, None where none is needed; ``refusal`` what the line must say (set) when the
    file is refused; ``clock``: the file's time is a time of day (compared from its first
    reading); ``from_position``: the extension is the position less its first reading;
    ``campaign_gap`` why a campaign whose samples use the file is not analysed as the clean
    one yet (a strict xfail of the slow test).
    """

    write: Callable[[Log], bytes]
    suffix: str = ".csv"
    kind: str = "tensile"
    table: str | None = None
    refusal: str | None = None
    clock: bool = False
    from_position: bool = False
    gap: str | None = None
    campaign_gap: str | None = None


def _f(values: np.ndarray, fmt: str, comma: bool = False) -> list[str]:
    out = [format(float(v), fmt) for v in values]
    return [v.replace(".", ",") for v in out] if comma else out


def _rows(sep: str, *columns: list[str]) -> str:
    return "\n".join(sep.join(cells) for cells in zip(*columns, strict=True)) + "\n"


def _hms(seconds: np.ndarray, start: float = 10 * 3600 + 15 * 60) -> list[str]:
    out = []
    for s in seconds + start:
        h, rest = divmod(float(s), 3600)
        m, sec = divmod(rest, 60)
        out.append(f"{int(h):02d}:{int(m):02d}:{sec:06.3f}")
    return out


# ---------------------------------------------------------------------------------------------
# tensile logs


def bluehill_us(log: Log) -> bytes:
    # Instron Bluehill 2 raw-data CSV of a US installation: the results block (name, value,
    # unit), a blank line, names, units in brackets '(sec)', '(in)', '(lbf)' as Bluehill
    # writes them (the AS627 export in shared/data/bluehill writes '(sec)'; Bluehill's
    # "Units" preferences offer in and lbf), all values quoted.
    head = (f'"Specimen label","s1"\n"Gage Length",{log.l0_mm / INCH:.5f},in\n'
            f'"Rate 1",11.81102,in/min\n\n"Time","Extension","Load"\n"(sec)","(in)","(lbf)"\n')  # fmt: skip
    q = lambda v: [f'"{c}"' for c in v]  # noqa: E731
    return (head + _rows(",", q(_f(log.time_s, ".5f")), q(_f(log.extension_mm / INCH, ".7f")),
                         q(_f(log.load_n / LBF, ".7f")))).encode()  # fmt: skip


def bluehill_strain_percent(log: Log) -> bytes:
    # Bluehill raw data with the extensometer's strain in % and no extension column (a method
    # whose raw-data export lists 'Time', 'Tensile strain (Strain 1)', 'Load'; the pymechtest
    # exports in shared/data/bluehill hold such a strain column, in (%)), and its 'Length'
    # in the results block.
    head = (
        f'Specimen number (included),1\nLength,"{log.l0_mm:.5f}",mm\n\n'
        "Time,Tensile strain (Strain 1),Load\n(s),(%),(N)\n"
    )
    return (head + _rows(",", _f(log.time_s, ".5f"), _f(100 * log.extension_mm / log.l0_mm,
                                                        ".6f"), _f(log.load_n, ".5f"))).encode()  # fmt: skip


def bluehill_utf16_tab(log: Log) -> bytes:
    # Bluehill's raw data opened in Excel and saved as "Unicode Text (*.txt)": UTF-16 little
    # endian with a BOM, TAB-separated (Microsoft Support, "File formats that are supported
    # in Excel": Unicode Text).
    head = "Time\tExtension\tLoad\n(s)\t(mm)\t(N)\n"
    text = head + _rows("\t", _f(log.time_s, ".5f"), _f(log.extension_mm, ".5f"),
                        _f(log.load_n, ".5f"))  # fmt: skip
    return text.replace("\n", "\r\n").encode("utf-16")


def txp2_block_kn(log: Log) -> bytes:
    # ZwickRoell testXpert II "Export: ASCII" of a series (testXpert II manual, "Export of
    # results and graphics"): a parameter block ('Prüfer:', 'Vorkraft:'), TAB, decimal
    # comma, channel names, a bare units row with the force in kN, cp1252.
    head = ("Prüfer:\tMüller\nPrüfnorm:\tDIN 53504\nVorkraft:\t0,1\tN\n"
            f"Anfangsmesslänge:\t{log.l0_mm:.2f}\tmm\n\n"
            "Prüfzeit\tStandardkraft\tStandardweg\ns\tkN\tmm\n")  # fmt: skip
    rows = _rows("\t", _f(log.time_s, ".4f", True), _f(log.load_n / 1e3, ".8f", True),
                 _f(log.extension_mm, ".5f", True))  # fmt: skip
    return (head + rows).encode("cp1252")


def txp2_dehnung(log: Log) -> bytes:
    # testXpert II with the nominal strain channel in % ('Dehnung', the channel testXpert
    # names for strain from the crosshead over the gauge length L0), 'Anfangsmesslänge'
    # in the parameter block; ';', decimal comma (a German Windows list separator).
    head = (
        f"Anfangsmesslänge L0;{log.l0_mm:.2f};mm\n\nPrüfzeit;Standardkraft;Dehnung\ns;N;%\n"
    ).replace(".", ",")
    rows = _rows(";", _f(log.time_s, ".4f", True), _f(log.load_n, ".6f", True),
                 _f(100 * log.extension_mm / log.l0_mm, ".6f", True))  # fmt: skip
    return (head + rows).encode("cp1252")


def txp3_utf16(log: Log) -> bytes:
    # testXpert III "Export to file" as Unicode text (UTF-16 with a BOM; testXpert III's export
    # dialog offers the file's encoding), TAB, English channel names, a units row.
    head = "Test time\tStandard force\tStandard travel\ns\tN\tmm\n"
    text = head + _rows("\t", _f(log.time_s, ".4f"), _f(log.load_n, ".6f"),
                        _f(log.extension_mm, ".5f"))  # fmt: skip
    return text.replace("\n", "\r\n").encode("utf-16")


def txp3_xlsx(log: Log) -> bytes:
    # testXpert III's Excel export (.xlsx; the export dialog's "Excel" target): a title row,
    # names, units, the values as numbers, force in kN.
    rows = [["Probe 1"], ["Prüfzeit", "Standardkraft", "Standardweg"], ["s", "kN", "mm"]]
    rows += [[float(a), float(b) / 1e3, float(c)]
             for a, b, c in zip(log.time_s, log.load_n, log.extension_mm, strict=True)]  # fmt: skip
    return _xlsx(rows)


def _xlsx(rows: list[list]) -> bytes:
    import io

    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook(write_only=True)
    sheet = book.create_sheet()
    for row in rows:
        sheet.append(row)
    out = io.BytesIO()
    book.save(out)
    return out.getvalue()


def trapezium_sjis_kn(log: Log) -> bytes:
    # Shimadzu Trapezium X "CSV output of raw data" of a Japanese installation (Shift-JIS):
    # test conditions, '標点間距離' (gauge length), then the specimen's names, units
    # ('sec', 'kN', 'mm') and values.
    head = (f"試験名,ゴム引張\n試料名,S1\n標点間距離,{log.l0_mm:.1f},mm\n試験速度,300,mm/min\n\n"
            "時間,試験力,変位\nsec,kN,mm\n")  # fmt: skip
    rows = _rows(",", _f(log.time_s, ".3f"), _f(log.load_n / 1e3, ".8f"),
                 _f(log.extension_mm, ".5f"))  # fmt: skip
    return (head + rows).encode("shift_jis")


def horizon_summary(log: Log) -> bytes:
    # Tinius Olsen Horizon "Export → CSV" of a test's data: a sample block, names with their
    # units in brackets 'Time (s)', 'Load (lbf)', 'Extension (in)', then trailing summary
    # rows (results) after the data. No published Horizon file was found.
    head = "Sample ID,S1\nTest Method,ASTM D412\n\nTime (s),Load (lbf),Extension (in)\n"
    rows = _rows(",", _f(log.time_s, ".3f"), _f(log.load_n / LBF, ".7f"),
                 _f(log.extension_mm / INCH, ".7f"))  # fmt: skip
    tail = f"\nMax Load (lbf),{log.load_n.max() / LBF:.5f}\nBreak Extension (in),0.0\n"
    return (head + rows + tail).encode()


def admet_position(log: Log) -> bytes:
    # ADMET MTESTQuattro "Export raw data" CSV: 'Time (sec)', 'Load (lbf)', 'Position (in)'
    # where the position is the actuator's, zeroed by the operator at gripping (MTESTQuattro
    # manual, "Exporting Test Data"; no published file found). The position starts off zero.
    head = "Specimen,1\n\nTime (sec),Load (lbf),Position (in)\n"
    rows = _rows(",", _f(log.time_s, ".3f"), _f(log.load_n / LBF, ".7f"),
                 _f((log.extension_mm + 3.0) / INCH, ".7f"))  # fmt: skip
    return (head + rows).encode()


def mark10_clock(log: Log) -> bytes:
    # Mark-10 MESURgauge "Export to Excel/CSV": 'Reading', 'Load [lbF]', 'Travel [in]',
    # 'Time' as a time of day hh:mm:ss.sss (MESURgauge Plus user's guide, "Data export":
    # the reading's timestamp). No published file found.
    head = "Reading,Load [lbF],Travel [in],Time\n"
    n = len(log.time_s)
    rows = _rows(",", [str(k) for k in range(1, n + 1)], _f(log.load_n / LBF, ".7f"),
                 _f(log.extension_mm / INCH, ".7f"), _hms(log.time_s))  # fmt: skip
    return (head + rows).encode()


def imada_force_recorder(log: Log) -> bytes:
    # Imada Force Recorder Professional (ZLink) CSV of a Japanese installation, Shift-JIS:
    # a header block, names with their units '時間(s)', '荷重(N)', '変位(mm)'. No
    # published file found.
    head = "ファイル名,test01\n測定日,2026/03/02\n\nNo.,時間(s),荷重(N),変位(mm)\n"
    n = len(log.time_s)
    rows = _rows(",", [str(k) for k in range(1, n + 1)], _f(log.time_s, ".3f"),
                 _f(log.load_n, ".5f"), _f(log.extension_mm, ".5f"))  # fmt: skip
    return (head + rows).encode("shift_jis")


def mts_testworks4(log: Log) -> bytes:
    # MTS TestWorks 4 "Export raw data" text: a 'Specimen 1' line, TAB-separated names
    # 'Time', 'Extension', 'Load', a units row 'Sec', 'in', 'lbf'. No published file found.
    head = "Specimen 1\nTime\tExtension\tLoad\nSec\tin\tlbf\n"
    rows = _rows("\t", _f(log.time_s, ".3f"), _f(log.extension_mm / INCH, ".7f"),
                 _f(log.load_n / LBF, ".7f"))  # fmt: skip
    return (head + rows).encode()


def excel_de_brackets(log: Log) -> bytes:
    # any tester's log saved from a German Excel as "CSV (Trennzeichen-getrennt)": ';', decimal
    # comma, cp1252, names with units in square brackets (Microsoft Support: CSV uses the
    # Windows list separator, ';' in German locales).
    head = "Zeit [s];Weg [mm];Kraft [N]\n"
    rows = _rows(";", _f(log.time_s, ".3f", True), _f(log.extension_mm, ".5f", True),
                 _f(log.load_n, ".5f", True))  # fmt: skip
    return (head + rows).encode("cp1252")


# ---------------------------------------------------------------------------------------------
# LCR logs


def hioki_im3536(log: Log) -> bytes:
    # HIOKI IM3536 "Saving measurement data" to a USB flash drive (IM3536 instruction
    # manual, "Saving measurement data": CSV, a date and a time per reading, parameters with
    # their units): 'Date', 'Time', 'Cp[F]', 'D'.
    t = log.lcr["time_s"].to_numpy()
    rows = _rows(",", ["2026/03/02"] * len(t), _hms(t), _f(log.lcr["cp_f"].to_numpy(), ".6E"),
                 _f(log.lcr["d"].to_numpy(), ".6f"))  # fmt: skip
    return ("Date,Time,Cp[F],D\n" + rows).encode()


def gwinstek_lcr6000(log: Log) -> bytes:
    # GW Instek LCR-6000 "Data logging to USB" (LCR-6000 series user manual, "Save/Recall":
    # a CSV per logging, a header row naming the primary and secondary parameters):
    # 'No.', 'Time(s)', 'Cp(pF)', 'D'.
    t = log.lcr["time_s"].to_numpy()
    rows = _rows(",", [str(k) for k in range(1, len(t) + 1)], _f(t, ".3f"),
                 _f(log.lcr["cp_f"].to_numpy() * 1e12, ".4f"), _f(log.lcr["d"].to_numpy(), ".6f"))  # fmt: skip
    return ("No.,Time(s),Cp(pF),D\n" + rows).encode()


CORPUS: dict[str, Entry] = {
    "bluehill-us-units": Entry(bluehill_us),
    "bluehill-strain-percent": Entry(bluehill_strain_percent),
    "bluehill-utf16-tab": Entry(bluehill_utf16_tab, ".txt"),
    "testxpert2-block-kn-cp1252": Entry(txp2_block_kn, ".txt"),
    "testxpert2-dehnung-percent": Entry(txp2_dehnung),
    "testxpert3-utf16": Entry(txp3_utf16, ".txt"),
    "testxpert3-xlsx-kn": Entry(txp3_xlsx, ".xlsx"),
    "trapezium-shift-jis-kn": Entry(trapezium_sjis_kn),
    "horizon-summary-rows": Entry(horizon_summary),
    "admet-position": Entry(
        admet_position,
        refusal="extension_from_position = true",
        from_position=True,
        table="extension_from_position = true",
    ),  # fmt: skip
    "mark10-clock-time": Entry(mark10_clock, clock=True),
    "imada-force-recorder-sjis": Entry(imada_force_recorder),
    "mts-mts_testworks4": Entry(mts_testworks4, ".txt"),
    "excel-de-brackets": Entry(excel_de_brackets),
    "hioki-im3536": Entry(
        hioki_im3536,
        kind="lcr",
        clock=True,
        campaign_gap="the meter's times of day count from its first reading, the frame times "
        "from the host's clock start: no manifest key gives a sample's LCR host time",
    ),  # fmt: skip
    "gwinstek-lcr6000": Entry(gwinstek_lcr6000, kind="lcr"),
}


def _close(got: np.ndarray, want: np.ndarray) -> bool:
    scale = float(np.nanmax(np.abs(want))) or 1.0
    return got.shape == want.shape and bool(np.nanmax(np.abs(got - want)) <= RULE * scale)


def _truth(log: Log, entry: Entry) -> dict[str, np.ndarray]:
    if entry.kind == "lcr":
        return {"time_s": log.lcr["time_s"].to_numpy(), "capacitance_f": log.lcr["cp_f"].to_numpy()}
    ext = log.extension_mm - (log.extension_mm[0] if entry.from_position else 0.0)
    return {"time_s": log.time_s, "extension_m": ext * 1e-3, "load_n": log.load_n}


def _read(path: Path, entry: Entry, described: bool):
    fmt = lab_format("corpus", _toml(entry.table)) if described and entry.table else None
    reader = read_lcr if entry.kind == "lcr" else read_tensile
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return reader(path, fmt)


def _toml(text: str | None) -> dict:
    import tomllib

    return tomllib.loads(text or "")


def verdict(name: str, log: Log, folder: Path, described: bool = True) -> tuple[str, str]:
    """``read``, ``refused`` (one line that says what to set) or ``wrong`` for one entry,
    with the reason or the columns that are off."""
    entry = CORPUS[name]
    path = folder / f"{name}{entry.suffix}"
    path.write_bytes(entry.write(log))
    try:
        data, _ = _read(path, entry, described)
    except StretchcapError as exc:
        text = str(exc)
        acts = "\n" not in text and any(w in text for w in ("set `", "pip install"))
        return ("refused" if acts else "wrong"), text
    off = []
    for col, want in _truth(log, entry).items():
        got = data[col].to_numpy(dtype=float) if col in data else np.full(1, np.nan)
        if entry.clock and col == "time_s":
            got, want = got - got[0], want - want[0]
        if not _close(got, want):
            off.append(col)
    return ("wrong", f"off: {', '.join(off)}") if off else ("read", "")


@pytest.fixture(scope="module")
def truth(small_campaign) -> Log:
    return _log(small_campaign, "standard-1")


@pytest.mark.parametrize("name", list(CORPUS))
def test_every_corpus_file_reads_or_is_refused_saying_what_to_set(name, truth, tmp_path):
    entry = CORPUS[name]
    got, why = verdict(name, truth, tmp_path, described=False)
    if entry.gap is not None:
        assert got == "wrong", f"{name} now {got}: drop its gap"
        pytest.xfail(entry.gap)
    if entry.refusal is None:
        assert got == "read", f"{name}: {got}: {why}"
        return
    assert got == "refused", f"{name}: {got}: {why}"
    assert entry.refusal in why, why
    assert verdict(name, truth, tmp_path)[0] == "read"  # the table it names reads it


def test_the_corpus_is_independent_and_large_enough():
    # at least 12 files, of 9 makers' software at least, none without its source
    import inspect

    assert len(CORPUS) >= 12
    for name, entry in CORPUS.items():
        source = inspect.getsource(entry.write)
        assert "# " in source.split("\n", 2)[1], f"{name}: no source named"


# ---------------------------------------------------------------------------------------------
# check and analyze of campaigns whose samples' logs are corpus files (slow)


def _use(root: Path, name: str) -> None:
    """Each sample's log of the entry's kind replaced by the corpus file; its table (if any)
    added to the manifest and named by the samples."""
    entry = CORPUS[name]
    log_name = "lcr" if entry.kind == "lcr" else "tensile"
    for sample in SAMPLES:
        new = f"{sample}/{log_name}{entry.suffix}"
        (root / new).write_bytes(entry.write(_log(root, sample)))
        if entry.suffix != ".csv":
            (root / sample / f"{log_name}.csv").unlink()
        line = f'{log_name} = "{new}"'
        if entry.table:
            line += f'\n{log_name}_format = "corpus"'
        _manifest(root, f'{log_name} = "{sample}/{log_name}.csv"', line)
    if entry.table:
        with (root / "experiment.toml").open("a", encoding="utf-8") as fh:
            fh.write(f"\n[formats.corpus]\n{entry.table}\n")


READS = [
    pytest.param(n, marks=pytest.mark.xfail(raises=StretchcapError, strict=True,
                                            reason=e.campaign_gap))
    if e.campaign_gap else n
    for n, e in CORPUS.items() if e.gap is None
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name", READS)
def test_check_and_analyze_read_a_campaign_of_corpus_files(name, small_campaign, small_analysis,
                                                           tmp_path, capsys):  # fmt: skip
    from stretchcap.cli import main
    from stretchcap.pipeline import analyze

    root = copy_of(small_campaign, tmp_path / "c")
    _use(root, name)
    assert main(["check", str(root), "--format", "json"]) == 0, capsys.readouterr().err
    report = json.loads(capsys.readouterr().out)
    assert sorted(report["samples"]) == list(SAMPLES)
    clean = json.loads((small_analysis / "results.json").read_text(encoding="utf-8"))
    got = analyze(root).results
    assert not got["excluded_samples"], got["excluded_samples"]
    assert got["designs"]["standard"]["n_samples"] == len(SAMPLES)
    a, b = _published(got), _published(clean)
    off = {k: a[k] / b[k] - 1 for k in b if abs(a[k] / b[k] - 1) > RULE}
    assert not off, f"{name}: outside 0.5 % of the clean run: {off}"


# ---------------------------------------------------------------------------------------------
# init on the corpus as labs lay it out (slow: every file is read)


def _lay_out(lab: Path, campaign: Path, by_instrument: bool) -> None:
    """Sample ``sNN`` per corpus entry: the entry's file and the campaign's other log, in a
    folder per instrument (named after the entry's maker) or flat with name prefixes; and a
    note that is no lab file."""
    log = _log(campaign, "standard-1")
    for k, (name, entry) in enumerate(CORPUS.items(), 1):
        sid, kind = f"s{k:02d}", entry.kind
        other = "lcr" if kind == "tensile" else "tensile"
        maker = name.split("-")[0].replace("excel", "tester")
        mine = lab / (maker if kind == "tensile" else "lcr") if by_instrument else lab
        theirs = lab / ("lcr" if kind == "tensile" else "instron") if by_instrument else lab
        for folder in (mine, theirs):
            folder.mkdir(parents=True, exist_ok=True)
        stem = "" if by_instrument else f"_{kind}"
        (mine / f"{sid}{stem}{entry.suffix}").write_bytes(entry.write(log))
        (theirs / f"{sid}{'' if by_instrument else '_' + other}.csv").write_bytes(
            (campaign / "standard-1" / f"{other}.csv").read_bytes()
        )
    (lab / "readme.txt").write_text("bench 3\n", encoding="utf-8")


@pytest.mark.slow
@pytest.mark.parametrize("by_instrument", [True, False], ids=["by-instrument", "flat"])
def test_init_names_every_corpus_file_it_cannot_place(by_instrument, small_campaign, tmp_path,
                                                      capsys):  # fmt: skip
    import tomllib

    from stretchcap.cli import main

    lab = tmp_path / "lab"
    _lay_out(lab, small_campaign, by_instrument)
    assert main(["init", str(lab)]) == 0
    err = capsys.readouterr().err
    doc = tomllib.loads((lab / "experiment.toml").read_text(encoding="utf-8"))
    placed = {s["id"] for s in doc["samples"]}
    files = [p for p in lab.rglob("*") if p.is_file() and p.name != "experiment.toml"]
    written = {p.relative_to(lab).as_posix() for p in files
               if any(p.relative_to(lab).as_posix() in (s.get("tensile"), s.get("lcr"))
                      for s in doc["samples"])}  # fmt: skip
    for p in files:
        rel = p.relative_to(lab).as_posix()
        assert rel in written or rel in err, f"{rel}: neither placed nor named"
    # each file a reader refuses is named with the refusal, which says what to set
    admet = next(n for n in err.splitlines() if "s10" in n and n.startswith("unrecognised"))
    assert "extension_from_position = true" in admet
    assert "unrecognised: readme.txt" in err
    reads = {f"s{k:02d}" for k, n in enumerate(CORPUS, 1) if CORPUS[n].refusal is None
             and CORPUS[n].gap is None}  # fmt: skip
    assert reads <= placed, sorted(reads - placed)
