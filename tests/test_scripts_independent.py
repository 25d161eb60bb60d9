"""The scripts that write raw_data/ compute their truth without the code under test (issue 22).

A generator that calls the reduction's own functions (cut-off sieve, representative size, chipping extent, lumped
group, forward indentation, debris PSD) makes every round trip cancel a bug present when raw_data/ was written.
So no script may import labreduce's reduction, physics, kernel, fit, PBM, PSD or reader modules; it may use
``labreduce.core`` and the file writers named in ``WRITERS`` (they format files, they compute no truth).
"""
from __future__ import annotations

import ast

import pytest

from conftest import ROOT

FORBIDDEN = ("labreduce.kinds", "labreduce.physics", "labreduce.kernels", "labreduce.fits", "labreduce.pbm",
             "labreduce.psd", "labreduce.readers")

#: (module, name) a generator may import from a forbidden package: writers of a file format, no physics
WRITERS = {("labreduce.readers.workbook", "write_workbook"): "writes the data-entry workbook layout (openpyxl, "
           "fixed metadata); the values it writes are computed by the script"}

#: scripts that are not generators of truth, exempt by name with the reason
EXEMPT = {
    "architecture_map.py": "draws the layer map from the package's own imports (a documentation tool)",
    "render_examples.py": "renders the example reports by running the program (its output is the program's)",
    "write_templates.py": "writes the data-entry templates from the kinds' schemas (the program's own layout)",
    "generate_bed_psds.py": "its final PSD is by design the PBM's prediction (documented SYNTHETIC, an input for "
                            "the validation pipeline, not a truth any test compares against); its initial PSD's "
                            "Sauter diameter is computed in the script",
}

SCRIPTS = sorted(p for p in (ROOT / "scripts").glob("*.py"))


def labreduce_imports(path):
    """(module, name or None) for every import of labreduce in a file, at any depth (function-local too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names if a.name.split(".")[0] == "labreduce"]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "labreduce":
            out += [(node.module, a.name) for a in node.names]
            out += [(f"{node.module}.{a.name}", None) for a in node.names if node.module == "labreduce"]
    return out


def forbidden_imports(path):
    bad = []
    for mod, name in labreduce_imports(path):
        if (mod, name) in WRITERS:
            continue
        if any(mod == f or mod.startswith(f + ".") for f in FORBIDDEN):
            bad.append(f"{mod}{'.' + name if name else ''}")
    return bad


def test_every_script_is_checked_or_exempt_by_name():
    names = {p.name for p in SCRIPTS}
    assert {n for n in names if n.startswith("generate_")}, "no generators found"
    assert set(EXEMPT) <= names, f"exempt scripts that do not exist: {set(EXEMPT) - names}"


@pytest.mark.parametrize("path", [p for p in SCRIPTS if p.name not in EXEMPT], ids=lambda p: p.name)
def test_script_does_not_import_the_code_under_test(path):
    assert forbidden_imports(path) == [], (
        f"{path.name} imports code under test: compute the truth with the script's own short implementation "
        "written from the thesis (labreduce.core and the WRITERS are allowed)")


def test_the_check_sees_a_forbidden_import(tmp_path):
    """The checker itself: module-level, aliased, function-local and package-attribute imports are all caught."""
    src = ("import numpy\nfrom labreduce.core.io import write_text\nimport labreduce.physics.impact as pi\n"
           "def f():\n    from labreduce.psd.debris import debris_psd_fractions\n"
           "from labreduce import kernels\n"
           "from labreduce.readers.workbook import write_workbook, read_workbook\n")
    p = tmp_path / "generate_x.py"
    p.write_text(src)
    assert sorted(forbidden_imports(p)) == ["labreduce.kernels", "labreduce.physics.impact",
                                            "labreduce.psd.debris.debris_psd_fractions",
                                            "labreduce.readers.workbook.read_workbook"]

