"""The entry of the ``jet`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/jet/__init__.py`` names by reference (imported on first use)."""
from labreduce.fits.modelselect import POLICIES
from labreduce.kinds.jet.reduction import BB_SOURCES, FIT_WEIGHTINGS, reduce, reduce_workbook
from labreduce.kinds.jet.result import JetCampaign, JetResult
from labreduce.kinds.jet.schema import SCHEMA, SETTING_MEANINGS
from labreduce.kinds.jet.steady import BED_MASS_BASES, STEADY_VALUES

__all__ = ["SCHEMA", "JetCampaign", "JetResult", "reduce", "reduce_workbook"]

# command-line option (argparse dest) → setting name
ARGUMENT_SETTINGS = {"basis": "bed_mass_basis", "threshold": "steady_threshold_percent", "count": "steady_count",
                     "steady_value": "steady_value", "bb_source": "bb_source", "exponents": "exponents",
                     "weighting": "fit_weighting", "model_selection": "model_selection"}


def add_arguments(p):
    p.add_argument("--basis", choices=BED_MASS_BASES, help="bed-mass basis of Eq 5-12 (default measurement)")
    p.add_argument("--threshold", type=float, help="steady-state threshold on e in %% (default 15)")
    p.add_argument("--count", type=int, help="consecutive e values below the threshold (default 2)")
    p.add_argument("--steady-value", choices=STEADY_VALUES, help="statistic of the steady window")
    p.add_argument("--bb-source", choices=BB_SOURCES, help="porous-base segments giving R_bb")
    p.add_argument("--exponents", help="'fit' (default) or x,y for the unification line, e.g. 2,1.7")
    p.add_argument("--weighting", "--fit-weighting", dest="weighting", choices=FIT_WEIGHTINGS,
                   help="fit weighting (default gls)")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): the simplest nested jet power law the data do not reject (no "
                        "threshold b_jet, a common exponent); full: always the thesis's form")


def settings_from_args(args) -> dict:
    given = {dest: getattr(args, dest, None) for dest in ARGUMENT_SETTINGS}
    return {ARGUMENT_SETTINGS[dest]: v for dest, v in given.items() if v is not None}
