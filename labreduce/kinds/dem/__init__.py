"""Experiment kind ``dem``: cyclone attrition from CFD-DEM collision and contact exports (thesis §4.3.7).

``labreduce reduce dem PATH --regions FILE [--json]``. PATH is one simulation folder (``simulation.toml`` and
``collisions*``, ``contacts*``, ``particles*``, ``coupling*`` exports) or a folder of such folders (several
simulations: then the power law across gas velocity, loading and size is fitted, as Table 4-4). The regions file
(TOML) is ``--regions``, else ``PATH/regions.toml``, else the ``region`` column of the exports.

``schema`` reads and aggregates the exports, ``reduction`` holds the equations (Eqs 4-44 to 4-55) and the
reduction of one simulation, ``result`` the result classes, ``figures`` their figures.
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.dem.entry"

KIND = register(ExperimentKind(
    name="dem", title="CFD-DEM cyclone attrition (collision and contact exports)", reduce=f"{_ENTRY}:reduce",
    schema=None, folder="dem", order=25, add_arguments=f"{_ENTRY}:add_arguments",
    settings_from_args=f"{_ENTRY}:settings_from_args",
    help="Post-process EDEM / LIGGGHTS collision, contact and particle exports of a cyclone simulation: per region "
         "collision frequency, collisions per particle (Eq 4-49), impact velocity and angle distributions, "
         "collision efficiency (Eq 4-51), chipping (Eqs 4-45..4-47) and Archard wear (Eqs 4-52..4-55) extents, "
         "the overall extent R = 1 - prod(1 - R_k) (Eq 4-44), and the power law across simulations (Table 4-4).",
    extra={"settings": f"{_ENTRY}:known_settings",
           "path_help": "one simulation folder (simulation.toml with collisions*, contacts*, particles* exports as "
                        "EDEM CSV or LIGGGHTS dumps) or a folder of them"}))

__getattr__ = forward_attributes(_ENTRY, ("reduce", "DEMResult"))
