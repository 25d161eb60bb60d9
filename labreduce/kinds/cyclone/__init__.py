"""Experiment kind ``cyclone``: multi-pass cyclone attrition tests, thesis Chapter 4.

A narrow size cut (15 g) passes a Stairmand cyclone 20 times; after each pass it is sieved on the cut-off sieve and
only the mother particles are fed to the next pass. ``schema`` reads and checks the workbooks, ``reduction``
reduces their DataFrames, ``result`` holds what comes out (with its ``figures`` and ``report``); ``entry`` holds
``reduce`` and the command-line options; this module registers the kind by reference (nothing of the kind is
imported until it is used). ``scripts/generate_cyclone.py`` builds the example campaign of
``raw_data/cyclone/``.
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.cyclone.entry"

KIND = register(ExperimentKind(
    name="cyclone", title="Cyclone multi-pass attrition tests", reduce=f"{_ENTRY}:reduce",
    schema="labreduce.kinds.cyclone.schema:SCHEMA", folder="cyclone", order=20,
    add_arguments=f"{_ENTRY}:add_arguments", settings_from_args=f"{_ENTRY}:settings_from_args",
    help="Reduce cyclone multi-pass attrition tests: R⁻, R⁺, R*, R per pass with the chaining check, the trend "
         "over passes and the mean per test, power indices on gas velocity, loading and size (one-variable and "
         "joint), the unification line R = c_cyc X − b_cyc with u_cyc,0 (Eq 4-4) or, when the data do not support "
         "the intercept, R = c_cyc X through the origin, and the cyclone kernel.",
    extra={"setting_meanings": f"{_ENTRY}:SETTING_MEANINGS"}))

__getattr__ = forward_attributes(_ENTRY, ("reduce", "SCHEMA", "SETTING_MEANINGS", "CycloneResult"))
