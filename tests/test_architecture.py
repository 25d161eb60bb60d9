"""The package's structure rules (issue 16), checked on the source itself.

- The layers and the independence of the experiment kinds are import-linter contracts in ``pyproject.toml``
  (``lint-imports``, run before the tests); this test runs the same check so that a plain ``pytest`` catches an
  upward import too.
- No function-local import of labreduce: such an import is how a cycle hides from the import graph. Lazy imports
  are for heavy optional third-party packages only.
- No module over 800 lines, no function over 150 lines.
"""
from __future__ import annotations

import ast
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT

PACKAGE = ROOT / "labreduce"
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 150


def _modules():
    return sorted(PACKAGE.rglob("*.py"))


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def test_no_function_local_import_of_labreduce():
    found = []
    for path in _modules():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in _functions(tree):
            for node in ast.walk(fn):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    names = [("." * node.level) + (node.module or "")] if node.level else [node.module or ""]
                if any(n == "labreduce" or n.startswith("labreduce.") or n.startswith(".") for n in names):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} in {fn.name}()")
    assert not found, "function-local imports of labreduce (move them to the top; fix the cycle):\n" + "\n".join(found)


def test_module_and_function_sizes():
    long_modules = []
    long_functions = []
    for path in _modules():
        text = path.read_text(encoding="utf-8")
        n = len(text.splitlines())
        if n > MAX_MODULE_LINES:
            long_modules.append(f"{path.relative_to(ROOT)}: {n} lines")
        for fn in _functions(ast.parse(text)):
            length = fn.end_lineno - fn.lineno + 1
            if length > MAX_FUNCTION_LINES:
                long_functions.append(f"{path.relative_to(ROOT)}:{fn.lineno} {fn.name}(): {length} lines")
    assert not long_modules and not long_functions, "\n".join(long_modules + long_functions)


def test_import_contracts_hold():
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.fail("lint-imports is not installed (it comes with the dev extras: pip install -e '.[dev]')")
    r = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
