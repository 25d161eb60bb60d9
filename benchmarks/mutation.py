"""Mutation testing of the physics modules (issue 22). Long: on demand, never in CI.

Two modes:

``python benchmarks/mutation.py --targeted``
    Applies each of the one-line mutations listed in issue 22 (the bugs no test caught before), runs the tests that
    should kill it, restores the file and prints which test file killed which mutant (the table of
    ``docs/verification.md``). A few minutes.

``python benchmarks/mutation.py [--modules physics/impact.py ...] [--max-children N]``
    Runs mutmut (a well-kept mutation tool: every operator, every line) over the physics modules, each with the
    tests that cover it, and prints the mutation score per module (killed / (killed + survived); timeouts count
    as killed, mutants mutmut could not check are listed). Hours for the full set; pass ``--modules`` to run one
    or two. Each module runs in a scratch copy of the committed tree (``git archive HEAD``), where mutmut mutates its
own copy in ``mutants/``.

The score target is >= 90 % killed in the physics modules; the survivors are listed in docs/verification.md
as killed by a new test or equivalent (with the reason).
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: module under test -> the test files that cover it (what mutmut runs for each mutant)
MODULE_TESTS = {
    "labreduce/physics/impact.py": ["tests/test_oracle_physics_impact.py", "tests/test_impact_thesis_tables.py"],
    "labreduce/physics/cyclone.py": ["tests/test_cyclone_physics.py"],
    "labreduce/physics/jet.py": ["tests/test_jet_physics.py", "tests/test_jet_equations.py"],
    "labreduce/physics/fluidisation.py": ["tests/test_jet_physics.py", "tests/test_oracle_pbm_bed.py"],
    "labreduce/physics/entrainment.py": ["tests/test_oracle_pbm_circulation.py"],
    "labreduce/physics/separation.py": ["tests/test_oracle_pbm_circulation.py"],
    "labreduce/physics/breakage.py": ["tests/test_impact_breakage.py"],
    "labreduce/fits/linear.py": ["tests/test_verification_intervals.py", "tests/test_stability_fits.py"],
    "labreduce/kernels/evaluate.py": ["tests/test_kernels_types.py", "tests/test_kernels_thesis.py"],
    "labreduce/pbm/units/bed.py": ["tests/test_oracle_pbm_bed.py"],
    "labreduce/pbm/units/cyclone.py": ["tests/test_oracle_pbm_circulation.py"],
    "labreduce/pbm/units/freeboard.py": ["tests/test_oracle_pbm_circulation.py"],
}

#: the mutations of issue 22 that no test caught before: (name, file, original text, mutated text, killing tests)
TARGETED = [
    ("jet weighting d/d_av inverted", "labreduce/pbm/units/bed.py", "r = rpj * d / d_av * dt",
     "r = rpj * d_av / d * dt", ["tests/test_oracle_pbm_bed.py"]),
    ("bubbling-bed weighting d_Saut/d inverted", "labreduce/pbm/units/bed.py", "r = rpb * d_sa / d * dt",
     "r = rpb * d / d_sa * dt", ["tests/test_oracle_pbm_bed.py"]),
    ("debris beta slope doubled", "labreduce/pbm/units/bed.py", "beta = 1.0 - p.c_beta * x_jet",
     "beta = 1.0 - 2.0 * p.c_beta * x_jet", ["tests/test_oracle_pbm_bed.py"]),
    ("Merry exponent 0.3 -> 0.2", "labreduce/physics/fluidisation.py", "(rho_g * d_or / (rho_p * d_p)) ** 0.3",
     "(rho_g * d_or / (rho_p * d_p)) ** 0.2", ["tests/test_oracle_pbm_bed.py"]),
    ("cyclone grade efficiency squared (inner vortex)", "labreduce/physics/separation.py",
     "    out = np.where(x < 1 / D, 0.0, np.where(x > D, 1.0, mid))\n    return out",
     "    out = np.where(x < 1 / D, 0.0, np.where(x > D, 1.0, mid))\n    return out ** 2",
     ["tests/test_oracle_pbm_circulation.py"]),
    ("cyclone grade efficiency squared (total)", "labreduce/physics/separation.py",
     "return eta_e + (1.0 - eta_e) * eta_inner", "return eta_e + (1.0 - eta_e) * eta_inner ** 2",
     ["tests/test_oracle_pbm_circulation.py"]),
    ("sign of the covariance term in the u_jet,0 SE", "labreduce/kinds/jet/fits.py",
     "- 2 * cov_bc / (b * c)", "+ 2 * cov_bc / (b * c)", ["tests/test_verification_intervals.py"]),
    ("Choi cluster-flux constant -9.12 -> -9.0", "labreduce/physics/entrainment.py", "math.exp(-9.12 - 0.0153",
     "math.exp(-9.0 - 0.0153", ["tests/test_oracle_pbm_circulation.py"]),
    ("bed expansion 1.06 -> 1.6", "labreduce/physics/entrainment.py", "((1.06 * u_mf + 1.0) / (1.06 * u_mf))",
     "((1.6 * u_mf + 1.0) / (1.06 * u_mf))", ["tests/test_oracle_pbm_circulation.py"]),
    ("regional chipping P-P factor 2 -> 1 (Eq 4-47, region averaging)", "labreduce/kinds/dem/reduction.py",
     "t_pp = np.nan_to_num(2.0 * R_pp * Ncp_pp * eta_pp)", "t_pp = np.nan_to_num(1.0 * R_pp * Ncp_pp * eta_pp)",
     ["tests/test_dem_extents.py"]),
]


def _pytest(tests: list[str], env: dict) -> int:
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    return subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode


def targeted() -> int:
    """Apply each targeted mutant in place, run its tests, restore; print the kill table (markdown)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": tempfile.mkdtemp(prefix="mut-numba-")}
    rows, alive = [], 0
    for name, rel, old, new, tests in TARGETED:
        path = ROOT / rel
        src = path.read_text()
        if src.count(old) != 1:
            rows.append(f"| {name} | `{rel}` | not applied: the original text is not (uniquely) there |")
            continue
        try:
            path.write_text(src.replace(old, new))
            rc = _pytest(tests, env)
        finally:
            path.write_text(src)
        killed = rc != 0
        alive += not killed
        rows.append(f"| {name} | `{rel}` | {'killed by ' + ', '.join(tests) if killed else 'SURVIVED'} |")
    print("| mutant | file | result |\n|---|---|---|\n" + "\n".join(rows))
    return 1 if alive else 0


#: prepended to the scratch copy's tests/conftest.py: mutmut runs pytest in-process from ``mutants/``, where the
#: editable install's import finder would otherwise hand the tests the unmutated package
_IMPORT_MUTATED = """import importlib as _importlib
import os as _os
import sys as _sys

if _os.path.basename(_os.getcwd()) == "mutants":
    _sys.path.insert(0, _os.getcwd())
    _sys.meta_path[:] = [f for f in _sys.meta_path if "editable" not in repr(f).lower()]
    for _k in [k for k in _sys.modules if k == "labreduce" or k.startswith("labreduce.")]:
        del _sys.modules[_k]
    _sys.path_importer_cache.clear()
    _importlib.invalidate_caches()
"""

_RESULT = re.compile(r"^\s*(\S+):\s*(killed|survived|timeout|no tests|suspicious|skipped|segfault|"
                     r"not checked|check was interrupted by user)\s*$")


def mutmut_scores(modules: list[str], max_children: int) -> int:
    """Run mutmut per module on a scratch copy of the repository; print the score per module."""
    if shutil.which("mutmut") is None:
        print("mutmut is not installed: pip install 'labreduce[dev]' (mutmut>=3)", file=sys.stderr)
        return 2
    print("| module | killed | survived | other | score |\n|---|---|---|---|---|")
    for mod in modules:
        tests = MODULE_TESTS.get(mod)
        if not tests:
            print(f"| {mod} | no tests listed in MODULE_TESTS | | | |")
            continue
        with tempfile.TemporaryDirectory(prefix="mutmut-") as tmp:
            work = Path(tmp) / "repo"
            work.mkdir()
            # the committed tree (HEAD), so an edit in progress or an applied --targeted mutant never leaks in
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], capture_output=True, check=True)
            subprocess.run(["tar", "-x", "-C", str(work)], input=archive.stdout, check=True)
            conftest = work / "tests" / "conftest.py"
            src = conftest.read_text()
            head = "from __future__ import annotations\n"
            conftest.write_text(src.replace(head, head + "\n" + _IMPORT_MUTATED, 1))
            cfg = work / "setup.cfg"
            nl = "\n    "
            cfg.write_text("[mutmut]\n"
                           "source_paths=labreduce\n"
                           f"only_mutate={mod}\n"
                           f"pytest_add_cli_args_test_selection={nl}{nl.join(tests)}\n"
                           f"also_copy={nl}raw_data/{nl}templates/{nl}scripts/{nl}reports/{nl}benchmarks/\n")
            env = {**os.environ, "PYTHONPATH": str(work / "mutants")}  # the mutated copy, not the original
            subprocess.run(["mutmut", "run", "--max-children", str(max_children)], cwd=work, env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            out = subprocess.run(["mutmut", "results", "--all", "true"], cwd=work, env=env, capture_output=True,
                                 text=True).stdout
        counts = {"killed": 0, "survived": 0, "other": 0}
        survivors = []
        for line in out.splitlines():
            m = _RESULT.match(line)
            if not m:
                continue
            status = m.group(2)
            if status in ("killed", "timeout"):
                counts["killed"] += 1
            elif status == "survived":
                counts["survived"] += 1
                survivors.append(m.group(1))
            else:
                counts["other"] += 1
        tot = counts["killed"] + counts["survived"]
        score = f"{counts['killed'] / tot:.0%}" if tot else "-"
        print(f"| {mod} | {counts['killed']} | {counts['survived']} | {counts['other']} | {score} |")
        for s in survivors:
            print(f"|   survivor | {s} | | | |")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--targeted", action="store_true", help="only the mutations listed in issue 22")
    ap.add_argument("--modules", nargs="*", default=sorted(MODULE_TESTS), help="modules for mutmut (repo paths)")
    ap.add_argument("--max-children", type=int, default=1, help="parallel mutmut workers (default 1)")
    a = ap.parse_args(argv)
    return targeted() if a.targeted else mutmut_scores(a.modules, a.max_children)


if __name__ == "__main__":
    raise SystemExit(main())
