"""Issue 19: the CLI starts without importing the reductions (the kind registry and the command modules load on
use). What is imported is checked, not how long it takes (timing is benchmarks/cli_start.py)."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from conftest import ROOT

HEAVY = ("numpy", "pandas", "scipy", "numba", "matplotlib", "pint", "statsmodels", "lmfit", "fpdf")


def _imported_after_parse(argv: list[str]) -> set[str]:
    """The modules imported by building the parser for ``argv`` (in a fresh interpreter)."""
    code = ("import sys, json\nfrom labreduce.cli.main import build_parser\n"
            f"build_parser({argv!r})\nprint(json.dumps(sorted(sys.modules)))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout))


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["reduce", "--help"], ["template", "impact"],
                                  ["kernels", "--help"], ["report", "--help"]])
def test_help_imports_no_numerical_library(argv):
    mods = _imported_after_parse(argv)
    heavy = sorted(m for m in mods if m.split(".")[0] in HEAVY)
    assert not heavy, f"{argv}: {heavy[:10]}"
    assert not any(m.startswith("labreduce.campaign") or m.endswith(".entry") for m in mods), argv


def test_reduce_kind_loads_that_kind_only():
    mods = _imported_after_parse(["reduce", "edx", "x.xlsx"])
    assert "labreduce.kinds.edx.entry" in mods
    others = [m for m in mods if m.endswith(".entry") and m != "labreduce.kinds.edx.entry"]
    assert others == []
    assert not any(m.startswith("labreduce.cli.pbm") or m.startswith("labreduce.cli.psd") for m in mods)


def test_import_labreduce_is_cheap_and_lazy():
    code = ("import sys, labreduce\nbefore = sorted(sys.modules)\nlabreduce.InputError\n"
            "print(any(m.startswith('pint') for m in before), 'labreduce.core.errors' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert r.stdout.split() == ["False", "True"], r.stderr


def test_command_table_names_every_command_module_with_its_help():
    from labreduce.cli import main as M

    modules = M.command_modules()
    assert sorted(M.COMMAND_GROUPS) == modules
    for name in modules:
        mod = __import__(f"labreduce.cli.{name}", fromlist=["register"])
        sub = argparse.ArgumentParser().add_subparsers()
        mod.register(sub)
        helps = {a.dest: a.help for a in sub._choices_actions}
        assert helps == {name: M.COMMAND_GROUPS[name]}, name  # the listed help is the module's own


def test_full_parser_still_has_every_kind_and_its_options():
    from labreduce import kinds
    from labreduce.cli.main import build_parser

    p = build_parser()  # no argv: every command in full
    for name, k in kinds.discover().items():
        args = p.parse_args(["reduce", name, "somewhere"])
        assert args.kind == name and args.path == "somewhere"
    args = p.parse_args(["reduce", "impact", "x", "--model-selection", "full"])
    assert args.model_selection == "full"
    with pytest.raises(SystemExit):
        p.parse_args(["reduce", "impact", "x", "--model-selection", "bogus"])


def test_lazy_parser_parses_the_named_kind_and_group(capsys):
    from labreduce.cli.main import build_parser, main

    argv = ["reduce", "cyclone", "x", "--fit-weighting", "ols"]
    assert build_parser(argv).parse_args(argv).fit_weighting == "ols"
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    listing = capsys.readouterr().out
    for name in ("run", "reduce", "template", "kernels", "pbm", "psd", "bench", "report"):
        assert f"    {name}" in listing, name  # every command is listed, loaded or not
