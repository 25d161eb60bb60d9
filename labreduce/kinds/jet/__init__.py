"""The jet experiment kind: fluidised-bed jet and bubbling-bed attrition from sleeve-filter weighings (thesis Ch. 5).

``schema`` (workbook and its reading) → ``steady``, ``fits``, ``design`` (pure functions) → ``reduction`` (the
reduction of a workbook or folder) → ``result`` (:class:`JetResult`, :class:`JetCampaign`), which calls
``figures``, ``report`` and ``validation`` (the PBM against the bed PSDs). ``entry`` holds
``reduce`` and the command-line options; this module registers the kind by reference.
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.jet.entry"

KIND = register(ExperimentKind(
    name="jet", title="Fluidised-bed jet and bubbling-bed attrition", reduce=f"{_ENTRY}:reduce",
    schema="labreduce.kinds.jet.schema:SCHEMA", folder="jet", order=40, add_arguments=f"{_ENTRY}:add_arguments",
    settings_from_args=f"{_ENTRY}:settings_from_args", extra={"setting_meanings": f"{_ENTRY}:SETTING_MEANINGS"},
    help="Reduce sleeve-filter weighings of a fluidised-bed jet-attrition campaign: normalised loss rates (Eqs "
         "5-12/5-13), steady windows by the 15 % criterion (Eq 5-14), R_bb, R_jet per condition (Eq 5-15), the jet "
         "power law, the unification line (c_jet, b_jet), u_jet,0 per orifice and the design checks of §5.3.1."))

__all__ = ["SCHEMA", "JetCampaign", "JetResult", "reduce", "reduce_workbook"]
__getattr__ = forward_attributes(_ENTRY, (*__all__, "SETTING_MEANINGS", "ARGUMENT_SETTINGS"))
