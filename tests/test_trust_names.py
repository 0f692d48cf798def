"""Issue 10, item 2: names are data.

Design and sample names are checked where they are read (the manifest, ``calibrate``);
names that reach generated C (a model file is read back as written) are escaped, so a
hostile design name cannot add code: each header is compiled with ``cc -std=c99 -Wall
-Werror -c`` and ``nm`` must list exactly the two functions the header defines (they are
``static inline``, so a translation unit that calls them is compiled) and nothing else.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess

import pytest

from _calibrated import exponent
from stretchcap._output import safe_file_name
from stretchcap.calibration import calibrate
from stretchcap.errors import StretchcapError
from stretchcap.export import c_identifier, export_c_header
from stretchcap.io._common import check_name

HOSTILE = [
    "*/ int evil(void){return 1;} /*",
    "a\n#include <stdio.h>\nint evil(void){return 1;}\n",
    "quote\" and 'single'",
    "back\\slash\\",
    "trigraph ??/\nint evil;",
    "ünïcødé ℃ 傳感器",
    "/* nested */ */ */",
    "\r\x00\x1b[31m",
]

GOOD = ["13.01_seg9_#1", "standard", "Probe (A) + 2", "ünï-2", "half-length"]


@pytest.mark.parametrize("name", GOOD)
def test_plain_labels_pass(name):
    assert check_name(name, "id") == name


@pytest.mark.parametrize(
    "name",
    [
        "a/b",
        "a\\b",
        "..",
        "x..y",
        " lead",
        "trail ",
        "",
        "tab\tx",
        "nl\nx",
        "a;b",
        7,
        ".",
        ".hid",
    ],  # fmt: skip
)
def test_bad_names_refused_naming_key(name):
    with pytest.raises(StretchcapError, match="design"):
        check_name(name, "design")


@pytest.mark.parametrize("name", [".", ".x", ".git"])
def test_a_name_starting_with_a_dot_is_refused_as_a_path(name):
    # "." would be the campaign folder itself, ".x" a hidden folder
    with pytest.raises(StretchcapError, match="leading '.' is not allowed"):
        check_name(name, "id")


def test_calibrate_checks_design_name():
    with pytest.raises(StretchcapError, match="design = '\\*/ int"):
        calibrate([0.0, 0.5, 1.0, 1.5], [1e-10, 1.2e-10, 1.4e-10, 1.6e-10], design=HOSTILE[0])


@pytest.mark.parametrize("name", HOSTILE)
def test_safe_file_name(name):
    out = safe_file_name(name)
    assert out and "/" not in out and "\\" not in out and not out.startswith(".")
    assert all(ch.isascii() and ch.isprintable() and ch != " " for ch in out)


@pytest.mark.parametrize("name", HOSTILE)
def test_hostile_header_compiles_to_only_its_functions(tmp_path, name):
    cc, nm = shutil.which("cc"), shutil.which("nm")
    if cc is None or nm is None:
        pytest.skip("no C compiler (cc) or nm on this machine")
    model = dataclasses.replace(exponent(), design=name)
    header = export_c_header(model, n_points=64)
    assert "\n" not in header.split("*/", 1)[0].split("\n", 1)[0]  # first comment line intact
    (tmp_path / "sensor.h").write_text(header)
    ident = c_identifier(name)
    (tmp_path / "use.c").write_text(
        '#include "sensor.h"\n'
        f"double use_a(double c) {{ return {ident}_strain_from_capacitance(c); }}\n"
        f"double use_b(double c, int *f) {{ return {ident}_strain_from_capacitance_flagged(c, f); }}\n"
    )
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Werror", "-O0", "-c", "use.c", "-o", "use.o"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
    )
    out = subprocess.run(
        [nm, "--defined-only", "-g", "use.o"], cwd=tmp_path, check=True, capture_output=True
    )
    symbols = {ln.split()[-1] for ln in out.stdout.decode().splitlines() if ln.strip()}
    assert symbols == {"use_a", "use_b"}
    every = subprocess.run([nm, "--defined-only", "use.o"], cwd=tmp_path, check=True,
                           capture_output=True)  # fmt: skip
    names = {ln.split()[-1] for ln in every.stdout.decode().splitlines() if ln.strip()}
    assert all(n.startswith(ident + "_") or n in symbols for n in names), names
