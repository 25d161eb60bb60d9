"""Material characterisation (thesis Chapter 2): nano-indentation, mercury porosimetry and EDX.

Three experiment kinds, each a sub-folder of a campaign's ``characterisation/`` folder:

- ``indentation`` (``characterisation/indentation/``): load-displacement exports, one CSV/TXT per indent or one
  XLSX sheet per indent, grouped by material in sub-folders (or a ``material:`` line in the file) →
  E and H per indent and per material (Table 2-5);
- ``porosimetry`` (``characterisation/porosimetry/``): porosimeter summaries → envelope, skeletal and bulk
  density, porosity (Table 2-4);
- ``edx`` (``characterisation/edx/``): mass fractions per spectrum → means, Mn/O against the manganese oxides
  (Table 2-1).

The measured densities, hardnesses and moduli form the materials registry (:mod:`labreduce.campaign.materials`).
"""
from __future__ import annotations

from labreduce.kinds import ExperimentKind, register
from labreduce.kinds.edx.reduction import SCHEMA as EDX_SCHEMA
from labreduce.kinds.edx.reduction import reduce_edx
from labreduce.kinds.indentation.reduction import reduce_indentation
from labreduce.kinds.porosimetry.reduction import SCHEMA as POROSIMETRY_SCHEMA
from labreduce.kinds.porosimetry.reduction import reduce_porosimetry


def _indentation_arguments(p) -> None:
    g = p.add_argument_group("Oliver-Pharr constants (the thesis gives none; defaults: ideal Berkovich diamond)")
    g.add_argument("--nu", type=float, metavar="NU", help="sample Poisson ratio (default 0.25)")
    g.add_argument("--k-ind", type=float, metavar="K", help="area function A = K h_c^2 (default 24.5)")
    g.add_argument("--E-ind", type=float, metavar="GPA", help="indenter modulus (default 1141 GPa)")
    g.add_argument("--nu-ind", type=float, metavar="NU", help="indenter Poisson ratio (default 0.07)")
    g.add_argument("--reference-load", type=float, metavar="MN",
                   help="maximum load whose indents give the material's E and H (default 25 mN, as the thesis)")
    g.add_argument("--keep-pop-ins", action="store_true", help="keep indents with pop-ins in the means")


def _indentation_settings(args) -> dict:
    s = {}
    for attr, key in (("nu", "nu"), ("k_ind", "k_ind"), ("E_ind", "E_ind_GPa"), ("nu_ind", "nu_ind"),
                      ("reference_load", "reference_load_mN")):
        v = getattr(args, attr, None)
        if v is not None:
            s[key] = v
    if getattr(args, "keep_pop_ins", False):
        s["exclude_pop_ins"] = False
    return s


def _edx_arguments(p) -> None:
    p.add_argument("--ratio", choices=("mean_of_ratios", "ratio_of_means"),
                   help="headline Mn/O definition (default mean_of_ratios; both are reported)")


def _edx_settings(args) -> dict:
    v = getattr(args, "ratio", None)
    return {"mn_o_ratio": v} if v else {}


from labreduce.kinds.edx import reduction as _edx  # noqa: E402
from labreduce.kinds.indentation import reduction as _ind  # noqa: E402
from labreduce.kinds.porosimetry import reduction as _poro  # noqa: E402

register(ExperimentKind(
    name="porosimetry", title="Mercury porosimetry: particle density and porosity", reduce=reduce_porosimetry,
    schema=POROSIMETRY_SCHEMA, folder="characterisation/porosimetry", order=5,
    help="Reduce mercury porosimetry summaries (one row per run) into envelope, skeletal and bulk density and "
         "porosity per material (Table 2-4).",
    extra={"settings": lambda: set(_poro.DEFAULT_SETTINGS)}))

register(ExperimentKind(
    name="indentation", title="Nano-indentation: Young's modulus and hardness (Oliver-Pharr)",
    reduce=reduce_indentation, schema=None, folder="characterisation/indentation", order=6,
    add_arguments=_indentation_arguments, settings_from_args=_indentation_settings,
    help="Fit the unloading branch of every load-displacement curve (CSV/TXT per indent, or one XLSX sheet per "
         "indent) with the Oliver-Pharr power law and compute S, h_c, A (Eq 2-2), E_r (Eq 2-1), E (Eq 2-3) and "
         "H (Eq 2-4); mean and CV per material (Table 2-5). Curves with a negative unloading slope or pop-ins are "
         "flagged and excluded.",
    extra={"path_help": "a load-displacement export (CSV/TXT per indent, or XLSX with one sheet per indent) or a "
                        "folder of them (material sub-folders allowed)",
           "settings": lambda: set(_ind.DEFAULT_SETTINGS) | {"instrument_max_load_mN"}}))

register(ExperimentKind(
    name="edx", title="EDX composition and Mn/O ratio", reduce=reduce_edx, schema=EDX_SCHEMA,
    folder="characterisation/edx", order=7, add_arguments=_edx_arguments, settings_from_args=_edx_settings,
    help="Average element mass fractions over spectra and compare the Mn/O mass ratio with the stoichiometric "
         "manganese oxides (Table 2-1).",
    extra={"settings": lambda: set(_edx.DEFAULT_SETTINGS)}))


def _write_materials(campaign, out, results, report: bool = True) -> dict | None:
    """Campaign hook: ``<out>/materials.json`` and ``materials.csv``, the registry built from this run's
    characterisation results (density, hardness, E with provenance), for the kernel files and other tools."""
    from pathlib import Path

    from labreduce.core.io import write_csv, write_json
    from labreduce.campaign.materials import materials_from_results, materials_table

    mats = materials_from_results(results)
    if not mats:
        return None
    out = Path(out)
    write_json(out / "materials.json", {name: m.to_dict() for name, m in mats.items()})
    write_csv(out / "materials.csv", materials_table(mats))
    return {"materials": {"path": "materials.json", "names": list(mats)}}  # relative: reruns elsewhere compare equal


def _register_hook() -> None:
    from labreduce.campaign.run import register_campaign_hook

    register_campaign_hook(_write_materials)


_register_hook()
