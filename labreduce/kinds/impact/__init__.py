"""Experiment kind ``impact``: single-particle impact tests (SPIT and Scirocco), thesis Chapter 3.

``schema`` reads the workbooks, ``reduction`` reduces their DataFrames, ``result`` holds what comes out (with its
``figures`` and ``report``); ``entry``
holds ``reduce`` and the command-line options. This module registers the kind by reference (nothing of the kind
is imported until it is used).
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.impact.entry"

KIND = register(ExperimentKind(
    name="impact", title="Single-particle impact tests (SPIT and Scirocco)", reduce=f"{_ENTRY}:reduce",
    schema="labreduce.kinds.impact.schema:SCHEMA", order=10, add_arguments=f"{_ENTRY}:add_arguments",
    settings_from_args=f"{_ENTRY}:settings_from_args", extra={"setting_meanings": f"{_ENTRY}:SETTING_MEANINGS"},
    help="Reduce single-particle impact tests: extents of breakage R⁻, R⁺, R*, R per run, the breakability fit "
         "R = αH/K_c²·ρ_p d_p v_p² sin θ − b_sp per material and washed state, transition velocities, angle and "
         "fatigue tables and Schumann plots."))

__getattr__ = forward_attributes(_ENTRY, ("reduce", "SCHEMA", "SETTING_MEANINGS", "ImpactResult"))
