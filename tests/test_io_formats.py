"""The registry of lab-file formats (stretchcap.io.formats): one example file per format, the
checks of a registration, the dispatch by name, description and sniff, and a toy format
registered here and nowhere else that ``read_tensile``, ``check`` and ``init``'s scan use.

The examples are a simulated campaign's own files (the virtual lab writes a Bluehill log and
an E4980A host log), a small CSV written here and the real files of ../shared/data (skipped
where absent). Dispatch must give the very table the format's own reader gives.
"""

from __future__ import annotations

import json
import re
import shutil
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings

from _shared import shared_data
from _trust import make_small_campaign, replace_in_manifest
from stretchcap import io
from stretchcap.cli import main
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import SNIFF_BYTES
from stretchcap.io.formats import (
    FORMATS,
    KINDS,
    file_head,
    formats_table,
    read_lab_file,
    read_lcr,
    read_tensile,
    recognise,
    register_format,
)
from stretchcap.io.lcr_columns import LcrFormat
from stretchcap.io.scan import draft_manifest, scan_lab
from stretchcap.pipeline.check import check_campaign
from test_io_fuzz import mangled

BLUEHILL = ["en-as627.csv", "en-pymechtest-no-ids-1.csv", "en-pymechtest-tens-no-yield-2.csv",
            "en-pymechtest-tens-yield-1.csv", "en-pymechtest-tens-yield-3.csv",
            "pl-rychlowski.csv", "zh-qiu-cyclic.csv"]  # fmt: skip


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_small_campaign(tmp_path_factory.mktemp("formats"))


def _uniaxial_csv(tmp: Path) -> Path:
    path = tmp / "uniaxial.csv"
    path.write_text("strain,stress_mpa\n0,0\n0.1,0.05\n0.2,0.09\n", encoding="utf-8")
    return path


def _vendor(layout: str) -> Callable[[Path, Path], Path]:
    """A campaign's tensile log rewritten in a vendor's layout (test_io_tensile_formats)."""

    def write(campaign: Path, tmp: Path) -> Path:
        from test_io_tensile_formats import LAYOUTS, _original

        path = tmp / f"{layout}.csv"
        path.write_bytes(LAYOUTS[layout][0](_original(campaign)))
        return path

    return write


def _mts(campaign: Path, tmp: Path) -> Path:
    from test_io_mts import mts_crosshead
    from test_io_tensile_formats import _original

    path = tmp / "DAQ - (Timed).txt"
    path.write_bytes(mts_crosshead(_original(campaign)))
    return path


def _tensile_table(campaign: Path, tmp: Path) -> Path:
    path = tmp / "table.csv"
    path.write_text("time,extension,load\ns,mm,N\n0,0,0\n0.1,0.05,0.2\n0.2,0.1,0.4\n")
    return path


# one example file of each registered format: (campaign, tmp_path) -> path
EXAMPLES: dict[str, Callable[[Path, Path], Path]] = {
    "bluehill": lambda c, t: c / "standard-1" / "tensile.csv",
    "testxpert2": _vendor("testxpert2"),
    "testxpert3": _vendor("testxpert3"),
    "trapezium": _vendor("trapezium-utf8"),
    "mts": _mts,
    "tensile-table": _tensile_table,
    "e4980": lambda c, t: c / "standard-1" / "lcr.csv",
    "stretchsense": lambda c, t: shared_data("stretchsense", "StretchTesting.csv"),
    "treloar": lambda c, t: shared_data("treloar1944", "Treloar.txt"),
    "srmd": lambda c, t: shared_data("srmd", "Dragon Skin 20.csv"),
    "csv": lambda c, t: _uniaxial_csv(t),
}


def _read_quietly(read: Callable[[], tuple[pd.DataFrame, dict]]) -> tuple[pd.DataFrame, dict]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a reader's notes (assumed units) are not the point
        return read()


def test_every_registered_format_has_an_example_here():
    assert set(EXAMPLES) == set(FORMATS), "add an example file of each new format to EXAMPLES"


@pytest.mark.parametrize("name", list(FORMATS))
def test_every_format_reads_an_example_of_its_own(name, campaign, tmp_path):
    spec = FORMATS[name]
    path = EXAMPLES[name](campaign, tmp_path)
    assert spec.kind in KINDS and spec.description and spec.recognised
    assert spec in recognise(path, spec.kind)  # its sniff recognises it
    own, own_meta = _read_quietly(lambda: spec.reader(path))
    assert len(own) > 0
    for fmt in (None, name):  # recognised, and named
        data, meta = _read_quietly(lambda fmt=fmt: read_lab_file(path, spec.kind, fmt))
        assert meta["format"] == name
        pd.testing.assert_frame_equal(data, own)  # the reader's own table, unchanged
        assert {k: v for k, v in meta.items() if k != "format"} == own_meta


@pytest.mark.parametrize("name", BLUEHILL)
def test_every_real_bluehill_export_is_read_by_dispatch_as_read_bluehill_reads_it(name):
    path = shared_data("bluehill", name)
    own, own_meta = _read_quietly(lambda: io.read_bluehill(path))
    data, meta = _read_quietly(lambda: read_tensile(path))
    assert meta["format"] == "bluehill"
    pd.testing.assert_frame_equal(data, own)
    assert meta == {**own_meta, "format": "bluehill"}


def test_a_manifest_description_is_read_by_the_format_that_takes_one(campaign, tmp_path):
    """A [formats.NAME] table (an LcrFormat) goes to the reader that takes ``fmt=``, as
    ``read_e4980(path, fmt=...)`` reads it; None-valued options are left out."""
    log = tmp_path / "semicolons.csv"
    table = pd.read_csv(campaign / "standard-1" / "lcr.csv", dtype=str)
    rows = [";".join(v.replace(".", ",") for v in row)
            for row in zip(table.time_s, table.cp_f, table.d, strict=True)]  # fmt: skip
    log.write_text("t;Cap;Loss\n" + "\n".join(rows) + "\n", encoding="utf-8")
    fmt = LcrFormat("semi", delimiter=";", decimal=",", columns={"t": "time s", "Cap": "cp F",
                                                                 "Loss": "d"})  # fmt: skip
    data, meta = read_lcr(log, fmt, interval_s=None)
    own, _ = io.read_e4980(log, fmt=fmt)
    assert meta["format"] == "e4980"
    pd.testing.assert_frame_equal(data, own)


# ---------------------------------------------------------------------------------------------
# a sniff refuses only what its reader refuses


def _sniffed(name: str, blob: bytes) -> None:
    """If ``name``'s parser reads ``blob``, the format's sniff recognises its head."""
    parse = {"bluehill": io.parse_bluehill, "e4980": io.parse_e4980,
             "stretchsense": io.parse_stretchsense}[name]  # fmt: skip
    try:
        _read_quietly(lambda: parse(blob))
    except StretchcapError:
        return
    assert FORMATS[name].sniff(blob[: SNIFF_BYTES + 1]), blob[:200]


@pytest.mark.parametrize("name", ["bluehill", "e4980", "stretchsense"])
def test_a_sniff_recognises_every_mangled_example_its_reader_reads(name, campaign, tmp_path):
    data = b"\n".join(EXAMPLES[name](campaign, tmp_path).read_bytes().split(b"\n")[:80])

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
              HealthCheck.function_scoped_fixture])  # fmt: skip
    @given(mangled(data))
    def run(blob: bytes) -> None:
        _sniffed(name, blob)

    run()


def test_a_header_beyond_the_head_is_undecided_so_recognised(campaign):
    """A Bluehill results block longer than the sniff's head: the header is past it, the
    sniff cannot rule the file out and says True; the reader reads it."""
    text = (campaign / "standard-1" / "tensile.csv").read_text(encoding="utf-8")
    block = "".join(f"Note {i},{'x' * 300}\n" for i in range(250))
    blob = (block + text).encode("utf-8")
    assert len(blob.split(b"\n", 250)[0]) < SNIFF_BYTES < len(block)
    _read_quietly(lambda: io.parse_bluehill(blob))  # reads
    assert FORMATS["bluehill"].sniff(blob[: SNIFF_BYTES + 1])
    assert not FORMATS["bluehill"].sniff(block.encode("utf-8")[:SNIFF_BYTES])  # all of a file


# ---------------------------------------------------------------------------------------------
# the checks of a registration


def _sniff(head: bytes) -> bool:
    return head.startswith(b"TOY")


def _reader(path):
    raise InputFileError(path, "never reads")


def test_a_duplicate_name_is_refused():
    before = dict(FORMATS)
    with pytest.raises(StretchcapError, match="'bluehill' is already registered"):
        register_format("bluehill", "tensile", _reader, _sniff, "again", recognised="TOY")
    assert FORMATS == before


def _raises(head: bytes) -> bool:
    raise IndexError("no head")


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"name": "Toy Log"}, "lower case"),
        ({"name": ""}, "lower case"),
        ({"kind": "frames"}, "invalid kind 'frames'; valid kinds: tensile, lcr"),
        ({"reader": "read_toy"}, "reader = 'read_toy' is not callable"),
        ({"sniff": None}, "sniff = None is not callable"),
        ({"reader": lambda: None}, "reader takes no path"),
        ({"sniff": _raises}, "sniff\\(b''\\) raised IndexError"),
        ({"sniff": lambda head: head[:3]}, "sniff\\(b''\\) returned b'', not a bool"),
        ({"description": " "}, "description must be a non-empty string"),
        ({"recognised": ""}, "recognised must be a non-empty string"),
    ],
)
def test_a_bad_entry_is_refused(changes, match):
    entry = {"name": "toy-bad", "kind": "tensile", "reader": _reader, "sniff": _sniff,
             "description": "a bad entry", "recognised": "starts with TOY", **changes}  # fmt: skip
    before = dict(FORMATS)
    with pytest.raises(StretchcapError, match=match):
        register_format(**entry)
    assert FORMATS == before


# ---------------------------------------------------------------------------------------------
# dispatch: names, options, files no format recognises


def test_a_named_format_of_another_kind_or_unknown_is_refused(campaign):
    path = campaign / "standard-1" / "tensile.csv"
    with pytest.raises(StretchcapError, match="invalid tensile format selection 'e4980' "
                       r"\('e4980' reads an LCR log\); valid names: bluehill"):  # fmt: skip
        read_tensile(path, "e4980")
    with pytest.raises(StretchcapError, match="invalid lcr format selection 'nope'"):
        read_lcr(path, "nope")
    with pytest.raises(StretchcapError, match="invalid kind selection 'frames'"):
        read_lab_file(path, "frames")


def test_an_option_the_reader_does_not_take_is_refused(campaign):
    path = campaign / "standard-1" / "tensile.csv"
    with pytest.raises(StretchcapError, match="'bluehill' takes no option interval_s "
                       r"\(its options: units, encoding\)"):  # fmt: skip
        read_tensile(path, interval_s=0.05)
    data, _ = read_tensile(path, interval_s=None)  # None: not given
    assert len(data) > 0


@pytest.mark.parametrize(
    "content",
    [b"", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"just some notes\nwithout columns\n"],
    ids=["empty", "binary", "notes"],
)
def test_a_file_no_format_recognises_gets_one_clear_error(tmp_path, content):
    path = tmp_path / "mystery.dat"
    path.write_bytes(content)
    with pytest.raises(InputFileError) as caught:
        read_tensile(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: not a tensile log of a format stretchcap reads")
    assert "no tensile format recognises it: tried bluehill: a time and an extension" in message
    # what to set comes first: the CLI's line is cut at 300 characters
    assert message.index("set the sample's `tensile_format") < message.index("tried bluehill")
    assert "\n" not in message


def test_the_cli_says_it_in_one_line(tmp_path, capsys):
    path = tmp_path / "mystery.dat"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    assert main(["cycles", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"stretchcap: error: {path}: not a tensile log") and "\n" not in err
    assert "tried bluehill" in err


def _lenient(path):
    warnings.warn("the lenient reader read it", UserWarning, stacklevel=2)
    return pd.DataFrame({"time_s": [0.0], "extension_m": [0.0]}), {}


def _refusing(path):
    raise InputFileError(path, "never reads", 3)


@pytest.fixture(params=["lenient", "refusing"])
def second(request) -> Iterator[str]:
    """A second tensile format whose sniff recognises every file: one that reads it (with a
    warning), or one that never does."""
    reader = {"lenient": _lenient, "refusing": _refusing}[request.param]
    register_format(request.param, "tensile", reader, lambda head: True, "a test's format",
                    recognised="anything")  # fmt: skip
    yield request.param
    FORMATS.pop(request.param)


def test_the_formats_that_recognise_a_file_are_tried_in_turn(tmp_path, campaign, second):
    bluehill = campaign / "standard-1" / "tensile.csv"
    assert _read_quietly(lambda: read_tensile(bluehill))[1]["format"] == "bluehill"  # first
    path = tmp_path / "back.csv"  # Bluehill's sniff takes it; its reader warns, then refuses
    path.write_text("Time,Extension\n1,0\n0,0\n", encoding="utf-8")
    with pytest.raises(StretchcapError, match="time"):
        _read_quietly(lambda: io.read_bluehill(path))
    if second == "refusing":
        with pytest.raises(InputFileError) as err:
            _read_quietly(lambda: read_tensile(path))
        assert re.fullmatch(r".*back.csv, line 3: a Bluehill tensile log, not read: time_s: time "
                            r"goes back \(1 then 0\) \(refused as tensile-table, refusing too: "
                            r"--verbose says why\)", str(err.value))  # fmt: skip
        notes = err.value.__notes__
        assert [n.split(":")[0] for n in notes] == [
            "as bluehill",
            "as tensile-table",
            "as refusing",
        ]
        assert notes[2] == "as refusing: line 3: never reads"
        return
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        data, meta = read_tensile(path)
    assert meta["format"] == "lenient" and len(data) == 1
    assert [str(w.message) for w in caught] == ["the lenient reader read it"]  # not Bluehill's


def test_a_missing_file_is_named_as_the_readers_name_it(tmp_path):
    with pytest.raises(InputFileError, match="nowhere.csv: cannot read"):
        read_tensile(tmp_path / "nowhere.csv")
    with pytest.raises(InputFileError, match="nowhere.csv: cannot read"):
        file_head(tmp_path / "nowhere.csv")


# ---------------------------------------------------------------------------------------------
# a toy format: one small reader and one registration, here; nothing else is edited

TOY_FIRST_LINE = "TOY TENSILE"


def read_toy(path: str | Path) -> tuple[pd.DataFrame, dict]:
    """A toy tensile log: the line ``TOY TENSILE``, then rows ``time_s extension_m load_n``."""
    lines = Path(path).read_text(encoding="ascii").splitlines()
    if not lines or lines[0] != TOY_FIRST_LINE:
        raise InputFileError(path, "not a toy tensile log", 1)
    rows = [[float(v) for v in line.split()] for line in lines[1:] if line.strip()]
    return pd.DataFrame(rows, columns=["time_s", "extension_m", "load_n"]), {"source": str(path)}


def sniff_toy(head: bytes) -> bool:
    return head.startswith(TOY_FIRST_LINE.encode() + b"\n")


@pytest.fixture
def toy() -> Iterator[None]:
    register_format("toy", "tensile", read_toy, sniff_toy, "the tests' toy tensile log",
                    recognised="a first line TOY TENSILE", label="a toy tensile log")  # fmt: skip
    yield
    FORMATS.pop("toy")


def _to_toy(bluehill: Path, toy: Path) -> pd.DataFrame:
    """The Bluehill log rewritten as a toy log, every number as it was read (repr)."""
    data, _ = _read_quietly(lambda: io.read_bluehill(bluehill))
    rows = zip(data.time_s, data.extension_m, data.load_n, strict=True)
    toy.write_text("\n".join([TOY_FIRST_LINE, *(f"{t!r} {x!r} {f!r}" for t, x, f in rows)]) + "\n")
    return data[["time_s", "extension_m", "load_n"]]


@pytest.fixture
def toy_campaign(campaign: Path, tmp_path: Path, toy: None) -> Path:
    """The campaign with standard-1's tensile log a toy log (``tensile.toy``); no truth."""
    root = tmp_path / "toy-lab"
    shutil.copytree(campaign, root)
    shutil.rmtree(root / "truth")
    _to_toy(root / "standard-1" / "tensile.csv", root / "standard-1" / "tensile.toy")
    (root / "standard-1" / "tensile.csv").unlink()
    replace_in_manifest('tensile = "standard-1/tensile.csv"', 'tensile = "standard-1/tensile.toy"')(
        root
    )
    return root


def test_a_registered_toy_format_is_dispatched_to(toy, campaign, tmp_path):
    path = tmp_path / "log.toy"
    want = _to_toy(campaign / "standard-1" / "tensile.csv", path)
    assert [f.name for f in recognise(path, "tensile")] == ["toy"]  # Bluehill's sniff says no
    data, meta = read_tensile(path)
    assert meta["format"] == "toy"
    pd.testing.assert_frame_equal(data, want)
    pd.testing.assert_frame_equal(read_tensile(path, "toy")[0], want)
    (tmp_path / "empty.dat").write_text("")
    with pytest.raises(InputFileError, match="tried bluehill: .*; toy: a first line TOY TENSILE"):
        read_tensile(tmp_path / "empty.dat")


def test_check_reads_a_toy_log_as_analyze_will(toy_campaign, campaign, capsys):
    toy, bluehill = check_campaign(toy_campaign), check_campaign(campaign)
    got, want = toy.samples["standard-1"], bluehill.samples["standard-1"]
    assert got.files["tensile"]["format"] == "toy" and want.files["tensile"]["format"] == "bluehill"
    assert got.excluded is None and got.suspect == want.suspect and got.notes == want.notes
    for key in ("rows", "time_span_s"):
        assert got.files["tensile"][key] == want.files["tensile"][key]
    assert {**got.files["lcr"], "path": ""} == {**want.files["lcr"], "path": ""}
    assert main(["check", str(toy_campaign), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["samples"]["standard-1"]["files"]["tensile"]["format"] == "toy"
    assert main(["check", str(toy_campaign)]) == 0
    assert "format 'toy'" in capsys.readouterr().out


def test_inits_scan_recognises_a_toy_log(toy_campaign):
    scan = scan_lab(toy_campaign)
    found = {s.id: s for s in scan.samples}["standard-1"].files["tensile"]
    assert found.kind == "tensile" and found.format == "toy"
    assert found.path.name == "tensile.toy" and not scan.unrecognised
    assert "tensile.toy" in draft_manifest(scan)
    assert "# recognised as a toy tensile log" in draft_manifest(scan)


def test_without_its_registration_the_toy_log_is_unrecognised(campaign, tmp_path):
    path = tmp_path / "log.toy"
    _to_toy(campaign / "standard-1" / "tensile.csv", path)
    assert "toy" not in FORMATS
    with pytest.raises(InputFileError, match="no tensile format recognises it"):
        read_tensile(path)
    assert scan_lab(tmp_path).unrecognised == [path]


# ---------------------------------------------------------------------------------------------
# the docs' table of formats is the registry's

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_the_docs_table_lists_every_registered_format(toy):
    table = formats_table().splitlines()
    assert table[0] == "| format | kind | reader | recognised by | reads |"
    rows = table[2:]
    assert len(rows) == len(FORMATS)
    for row, spec in zip(rows, FORMATS.values(), strict=True):
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        reader = f"{{func}}`{spec.reader.__module__}.{spec.reader.__qualname__}`"
        assert cells == [f"`{spec.name}`", spec.kind, reader, spec.recognised, spec.description]
    assert "`toy`" in table[-1]  # one registration, and the table has it


def test_lab_files_page_shows_the_table_the_docs_build_fills_in():
    page = (DOCS / "lab-files.md").read_text(encoding="utf-8")
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    assert page.count("<!-- formats -->") == 1
    assert 'FORMATS_MARKER = "<!-- formats -->"' in conf and "formats_table()" in conf
