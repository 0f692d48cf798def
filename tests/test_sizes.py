"""Size limits of docs/architecture.md: a concern that grows past them becomes a package.

- a module holds at most ``MAX_MODULE_LOC`` lines of code (docstrings, comments and blank
  lines not counted);
- a function spans at most ``MAX_FUNCTION_LINES`` lines, from its ``def`` to its last line
  (its docstring and nested functions included, decorators not).
"""

from __future__ import annotations

import ast
import functools
import io
import tokenize
from pathlib import Path

import stretchcap
from test_layers import module_files  # dotted module name → file, as the layer test sees them

SRC = Path(stretchcap.__file__).resolve().parent
MAX_MODULE_LOC = 600
MAX_FUNCTION_LINES = 80

# Exceptions to the limits, each with its size (none today). The test fails when an entry is
# no longer over the limit or has grown, so the lists only shrink.
KNOWN_LARGE_MODULES: dict[str, int] = {}
KNOWN_LONG_FUNCTIONS: dict[str, int] = {}

_NOT_CODE = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
             tokenize.ENDMARKER, tokenize.ENCODING}  # fmt: skip


def lines_of_code(source: str) -> int:
    """Lines that hold code: not blank, not only a comment, not part of a docstring."""
    docstrings = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            first = node.body[0] if node.body else None
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                docstrings.update(range(first.lineno, first.end_lineno + 1))
    code = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in _NOT_CODE:
            code.update(range(tok.start[0], tok.end[0] + 1))
    return len(code - docstrings)


def function_lengths(source: str) -> dict[str, int]:
    """``qualified.name`` → lines from ``def`` to the function's last line."""
    lengths = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                name = prefix + child.name
                if not isinstance(child, ast.ClassDef):
                    lengths[name] = child.end_lineno - child.lineno + 1
                visit(child, name + ".")
            elif not isinstance(child, ast.expr):  # no def inside an expression: not walked
                visit(child, prefix)

    visit(ast.parse(source), "")
    return lengths


@functools.cache  # both limit tests read the same tree: parse it once
def offenders(root: Path) -> tuple[dict[str, int], dict[str, int]]:
    """(modules over the code limit, functions over the length limit) with their sizes."""
    modules, functions = {}, {}
    for name, path in module_files(root).items():
        source = path.read_text(encoding="utf-8")
        # lines of code never outnumber lines: only a longer file needs them counted
        if source.count("\n") >= MAX_MODULE_LOC and (n := lines_of_code(source)) > MAX_MODULE_LOC:
            modules[name] = n
        for func, n in function_lengths(source).items():
            if n > MAX_FUNCTION_LINES:
                functions[f"{name}:{func}"] = n
    return modules, functions


def _check(found: dict[str, int], known: dict[str, int], what: str) -> list[str]:
    problems = [f"{k}: {n} {what}" for k, n in found.items() if k not in known]
    problems += [
        f"{k}: {n} {what}, was {known[k]}" for k, n in found.items() if n > known.get(k, n)
    ]
    problems += [f"{k}: within the limit now; remove it from the allow-list" for k in known
                 if k not in found]  # fmt: skip
    return problems


def test_no_module_over_the_limit():
    modules, _ = offenders(SRC)
    problems = _check(modules, KNOWN_LARGE_MODULES, f"lines of code (limit {MAX_MODULE_LOC})")
    assert not problems, "\n".join(problems)


def test_no_function_over_the_limit():
    _, functions = offenders(SRC)
    problems = _check(functions, KNOWN_LONG_FUNCTIONS, f"lines (limit {MAX_FUNCTION_LINES})")
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------------------------
# the counters themselves


def test_lines_of_code_skip_docstrings_comments_and_blanks():
    source = '''"""Module
docstring."""

# a comment
X = 1  # code with a comment


class A:
    """Class docstring."""

    y = """a string that is data,
    not a docstring"""

    def f(self):
        """Function docstring."""
        return 2
'''
    assert lines_of_code(source) == 6  # X, class, y (2 lines), def, return


def test_function_lengths_include_nested_functions(tmp_path):
    source = "def outer():\n    def inner():\n        return 1\n\n    return inner\n"
    assert function_lengths(source) == {"outer": 5, "outer.inner": 2}
    root = tmp_path / "stretchcap"
    root.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (root / "__init__.py").write_text("")
    (root / "big.py").write_text(f"def long():\n{body}\n" + "Y = 0\n" * MAX_MODULE_LOC)
    assert offenders(root) == (
        {"stretchcap.big": MAX_FUNCTION_LINES + 1 + MAX_MODULE_LOC},
        {"stretchcap.big:long": MAX_FUNCTION_LINES + 1},
    )
