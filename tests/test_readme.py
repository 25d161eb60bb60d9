"""Issue 19: every example of the README runs, on files of the project only.

- The ```python blocks run in order, as one notebook would, in a scratch folder that sees the project's
  raw_data/ (so a block writing ``thesis.json`` writes it there).
- Every ``labreduce`` command of the ```bash blocks parses (the command, its sub-command and options exist) and
  names no file outside the project; the fast ones (kernels, template, psd stats/fit, characterisation reductions,
  pbm cases) run and exit 0.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from conftest import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def _blocks(lang: str) -> list[str]:
    return [body for kind, body in FENCE.findall(README) if kind == lang]


def _commands() -> list[list[str]]:
    """Every `labreduce ...` command line of the bash blocks, as argv (continuations joined, comments and pipes
    and redirections cut)."""
    out = []
    for body in _blocks("bash"):
        text = body.replace("\\\n", " ")
        for line in text.splitlines():
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("cd "):
                    continue
                for cmd in part.split(";"):
                    cmd = cmd.strip()
                    if not cmd.startswith("labreduce "):
                        continue
                    words = shlex.split(cmd, comments=True)
                    cut = [i for i, w in enumerate(words) if w in ("|", ">", ">>")]
                    out.append(words[1:cut[0] if cut else None])
    return out


COMMANDS = _commands()


def test_readme_has_examples():
    assert len(_blocks("python")) >= 3 and len(COMMANDS) >= 40


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    (tmp_path / "raw_data").symlink_to(ROOT / "raw_data", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


@pytest.mark.slow
def test_python_examples_run(scratch):
    import matplotlib.pyplot as plt

    namespace: dict = {}
    for i, block in enumerate(_blocks("python")):
        exec(compile(block, f"README.md python block {i + 1}", "exec"), namespace)  # noqa: S102
    plt.close("all")
    assert (scratch / "thesis.json").is_file()
    assert namespace["run"].mass_balance_rel_error < 1e-9  # the PBM block ran to its end


@pytest.mark.parametrize("argv", COMMANDS, ids=[" ".join(a)[:60] for a in COMMANDS])
def test_shell_example_parses_and_uses_project_files(argv):
    from labreduce.cli.main import build_parser

    build_parser(argv).parse_args(argv)  # SystemExit (a usage error) fails the test
    for w in argv:
        assert not w.startswith("../") and "/work/" not in w, f"outside the project: {w}"
        if w.startswith("raw_data/") and "*" not in w:
            assert (ROOT / w).exists(), w


def _fast(argv: list[str]) -> bool:
    if argv[0] == "kernels":
        return "raw_data" not in argv  # export of a campaign reduces it: parse-checked only
    if argv[0] == "template" or argv[:2] in (["psd", "stats"], ["psd", "fit"], ["pbm", "cases"]):
        return True
    return argv[0] == "reduce" and argv[1] in ("porosimetry", "edx", "indentation")


FAST = [a for a in COMMANDS if _fast(a)]


def test_fast_shell_examples_run(scratch, capsys):
    from labreduce.cli.main import main

    assert len(FAST) >= 10
    (scratch / "thesis.json").unlink(missing_ok=True)
    for argv in sorted(FAST, key=lambda a: a[:2] != ["kernels", "export"]):  # the exports write what others read
        code = main(list(argv))
        err = capsys.readouterr().err
        assert code == 0, f"labreduce {' '.join(argv)}: exit {code}: {err[-500:]}"
