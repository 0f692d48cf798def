"""The README's Python example is itself a test (and its numbers the paper's)."""

import re
import shlex
import shutil
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "README has no python example"
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
    assert "-14.4%" in capsys.readouterr().out  # the paper: "almost 15 %"


def _console_commands() -> list[str]:
    """Every ``stretchcap …`` line of the README's command-line section, comments removed."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## On the command line") :]
    block = re.search(r"```console\n(.*?)```", section, re.S).group(1)
    lines = [line.split(" #", 1)[0].strip() for line in block.splitlines()]
    return [line for line in lines if line.startswith("stretchcap ")]


@pytest.mark.slow
def test_readme_commands_run_as_written(tmp_path, monkeypatch, capsys, demo_run):
    """Each README command runs in order in a fresh folder holding the shipped examples/.

    ``stretchcap demo`` is the session's one demo run (``demo_run``, conftest.py: the same
    command, into a folder of its own), shared with the demo and docs tests."""
    from stretchcap.cli import main

    commands = _console_commands()
    assert len(commands) >= 10
    shutil.copytree(README.parent / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    for command in commands:
        if shlex.split(command) == ["stretchcap", "demo"]:
            assert (demo_run / "exit_code").read_text() == "0"
            continue
        code = main(shlex.split(command)[1:])
        out = capsys.readouterr()
        assert code in (0, None), f"{command!r} exited {code}: {out.err}"
    assert (tmp_path / "lab-results" / "results.json").is_file()
    assert (tmp_path / "sensor_strain.h").is_file()
    assert (tmp_path / "widths.csv").is_file()
    assert (tmp_path / "model.json").is_file()
