"""The entry of the ``cyclone`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/cyclone/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

from labreduce.fits.modelselect import POLICIES, SELECTION_MEANINGS
from labreduce.kinds.cyclone.reduction import reduce_cyclone_tables
from labreduce.kinds.cyclone.result import FIT_ERRORS, FIT_WEIGHTINGS, CycloneResult
from labreduce.kinds.cyclone.schema import SCHEMA, read_cyclone

SETTING_MEANINGS = {
    "balance_resolution_g": "balance resolution; passes with debris at or below it are excluded from fits",
    "chain_tolerance_g": "largest excess of a pass feed over the previous mother mass accepted (with a warning)",
    "breakability_m2_J": "single-particle breakability index αH/K_c² in the lumped group X",
    "representative_size": "representative size of a sieve cut (arithmetic as Table 4-1, or geometric)",
    "power_law_method": "which power-law exponents are reported as the result (joint or one_variable)",
    "min_passes": "passes remaining after exclusions for a test to enter the fits",
    "velocity_rtol": "relative difference between a given and a computed velocity/loading before a warning",
    "fit_weighting": "estimator of the unification line: passes (default; WLS with 1/SE² of each test's mean over "
                     "its passes), ols (the thesis's) or relative (FGLS for var(R) = s0² + c²R̂², as the impact kind)",
    "fit_errors": "standard errors of the unification line and its intercept test: auto (textbook for ols and "
                  "passes, HC3 for relative), nonrobust or HC3 (robust Wald F-test of the intercept)",
    **SELECTION_MEANINGS,
}


def reduce(path: Path, **settings) -> CycloneResult:
    """Read every cyclone workbook at ``path`` (a workbook, a CSV folder, or a folder of them) and reduce them.

    All tests of all workbooks are pooled for the power laws and the unification line (test ids must be unique
    across workbooks). ``settings`` override each workbook's sheet 'settings' (keys of
    :data:`~labreduce.kinds.cyclone.reduction.DEFAULT_SETTINGS`).
    """
    s = read_cyclone(path, settings)
    return reduce_cyclone_tables(s.conditions, s.passes, s.schumann, s.settings, s.geometries, s.flags, s.files)


def add_arguments(p):
    p.add_argument("--resolution-g", type=float, help="balance resolution in g (default 1e-4)")
    p.add_argument("--chain-tolerance-g", type=float, help="chaining tolerance in g (default 10 x resolution)")
    p.add_argument("--breakability", type=float, help="αH/K_c² in m²/J (default 2.69e-5, Table 3-3)")
    p.add_argument("--size", choices=("arithmetic", "geometric"), help="representative size of a cut")
    p.add_argument("--power-law", choices=("joint", "one_variable"), help="which exponents are the result")
    p.add_argument("--fit-weighting", choices=FIT_WEIGHTINGS,
                   help="estimator of the unification line: passes (default; WLS with the SE of each test's mean), "
                        "ols (the thesis's) or relative (FGLS for a relative scatter of R)")
    p.add_argument("--fit-errors", choices=FIT_ERRORS,
                   help="errors of the unification line: auto (textbook for ols and passes, HC3 for relative), "
                        "nonrobust or HC3")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): the unification line through the origin (b_cyc = 0) unless an F-test "
                        "rejects it; full: always the line with intercept (the thesis's Eq 4-3 fit)")


def settings_from_args(args) -> dict:
    s = {}
    for attr, key in (("resolution_g", "balance_resolution_g"), ("chain_tolerance_g", "chain_tolerance_g"),
                      ("breakability", "breakability_m2_J"), ("size", "representative_size"),
                      ("power_law", "power_law_method"), ("model_selection", "model_selection"),
                      ("fit_weighting", "fit_weighting"), ("fit_errors", "fit_errors")):
        v = getattr(args, attr, None)
        if v is not None:
            s[key] = v
    return s
