"""The entry of the ``impact`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/impact/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

from labreduce.fits.modelselect import POLICIES, SELECTION_MEANINGS
from labreduce.kinds.impact.reduction import reduce_impact_tables
from labreduce.kinds.impact.result import ImpactResult
from labreduce.kinds.impact.schema import SCHEMA, read_impact


def reduce(path: Path, **settings) -> ImpactResult:
    """Read every impact workbook at ``path`` (a workbook, a CSV folder or a folder of them) and reduce them;
    ``settings`` override the workbooks' sheets 'settings'."""
    s = read_impact(path)
    return reduce_impact_tables(s.runs, s.materials, s.calibration, s.sieve, {**s.settings, **settings},
                                files=s.files, flags=s.flags)


SETTING_MEANINGS = {
    "balance_resolution_g": "balance resolution [g]: the smallest debris mass counted, and the floor of the "
                            "weighing noise in the fit's variance model",
    "representative_size": "size of a sieve cut in X = ρ_p d_p v_p² sin θ: geometric or arithmetic mean of its sieves",
    "r_definition": "extent of breakage fitted: R (mean of R⁻ and R⁺, default), R_minus, R_plus or R_star",
    "sieve_series_um": "sieve series [µm] the cut-off sieve is chosen from when the runs leave it blank",
    "cutoff_steps": "sieves below the feed's lower size that make the cut-off sieve (thesis: two)",
    "fit_inclined": "pool inclined impacts in the breakability fit through X ∝ sin θ",
    "fit_weighting": "relative: FGLS for var(R) = s₀² + c²R̂² (default); ols: the textbook line",
    "fit_errors": "HC3 (robust, default) or nonrobust standard errors of the breakability line",
    **SELECTION_MEANINGS,
}


def add_arguments(p):
    p.add_argument("--r-definition", choices=("R", "R_minus", "R_plus", "R_star"), help="extent fitted (default R)")
    p.add_argument("--size", choices=("geometric", "arithmetic"), help="representative size of a cut")
    p.add_argument("--resolution-g", type=float, help="balance resolution in g (default 1e-4)")
    p.add_argument("--normal-only", action="store_true", help="fit normal impacts only")
    p.add_argument("--weighting", "--fit-weighting", dest="weighting", choices=("relative", "ols"),
                   help="relative (default: WLS for constant relative scatter) or ols")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): drop the intercept b_sp when the data do not reject the line through "
                        "the origin; full: always fit the thesis's line with intercept")


def settings_from_args(args) -> dict:
    s = {}
    if getattr(args, "r_definition", None):
        s["r_definition"] = args.r_definition
    if getattr(args, "size", None):
        s["representative_size"] = args.size
    if getattr(args, "resolution_g", None) is not None:
        s["balance_resolution_g"] = args.resolution_g
    if getattr(args, "weighting", None):
        s["fit_weighting"] = args.weighting
    if getattr(args, "normal_only", False):
        s["fit_inclined"] = False
    if getattr(args, "model_selection", None):
        s["model_selection"] = args.model_selection
    return s
