"""Our JSON files' reading (io/_json): an integer past Python's conversion limit named by key."""

import json
import sys

import pytest

from stretchcap.errors import InputFileError
from stretchcap.io._json import json_leaves, load_json

LONG = "9" * 5000  # over Python's int-str conversion limit (4300 digits by default)


def test_json_leaves_name_each_value_by_its_key_path_in_file_order():
    value = {"a": {"b": [1, {"c": None}]}, "d": "x"}
    assert list(json_leaves(value)) == [("a.b[0]", 1), ("a.b[1].c", None), ("d", "x")]
    assert list(json_leaves(3)) == [("", 3)]


@pytest.mark.parametrize(
    "text, key, line",
    [
        ('{"schema_version": 6,\n "designs": {"std": {"c0_pf": ' + LONG + "}}}", "designs.std.c0_pf", 2),
        ('{"offsets": [1, 2,\n\n -' + LONG + "]}", "offsets[2]", 3),
        (LONG, None, 1),
    ],
)  # fmt: skip
def test_a_long_integer_is_refused_naming_its_key_and_line(tmp_path, text, key, line):
    """Issue 24: refused without naming the key; now as the manifest's reader names it."""
    path = tmp_path / "results.json"
    path.write_text(text)
    with pytest.raises(InputFileError) as info:
        load_json(path)
    limit = sys.get_int_max_str_digits()
    where = "" if key is None else f"{key} = "
    expected = f"an integer of more than {limit} digits: not a file we wrote"
    assert str(info.value) == f"{path}, line {line}: {where}{expected}"


def test_datasheet_names_the_key_of_a_long_integer_in_results(tmp_path, capsys):
    from stretchcap.cli import main

    path = tmp_path / "results.json"
    path.write_text(json.dumps({"schema_version": 6, "designs": {"std": {"c0_pf": 1}}})
                    .replace('"c0_pf": 1', '"c0_pf": ' + LONG))  # fmt: skip
    assert main(["datasheet", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err, err
    assert err.startswith(f"stretchcap: error: {path}, line 1: designs.std.c0_pf = an integer")
    assert not (tmp_path / "o").exists()
