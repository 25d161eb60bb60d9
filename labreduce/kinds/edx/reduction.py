"""EDX composition: element mass fractions per spectrum, their mean and spread, and the Mn/O mass ratio against the
stoichiometric manganese oxides (thesis Section 2.3.1, Table 2-1).

The thesis averaged 16 spectra per specimen and reports Mn/O = 2.01 for F-CLC, whereas the ratio of its averaged
fractions is 57.5/29 = 1.98: the mean of per-spectrum ratios and the ratio of mean fractions differ. Both are
computed; ``mn_o_ratio`` chooses the headline one (default ``"mean_of_ratios"``, the thesis's apparent choice).

Stoichiometric ratios are computed from the IUPAC standard atomic weights (Mn 54.938043, O 15.999; CIAAW 2021), so
Mn₃O₄ is 2.575, not the 2.56 printed in Table 2-1b.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag
from labreduce.core.stats import mean_cv
from labreduce.readers.workbook import row_error

ATOMIC_MASS = {"Mn": 54.938043, "O": 15.999, "Fe": 55.845, "C": 12.011, "Al": 26.9815384, "Si": 28.085,
               "K": 39.0983, "Ti": 47.867, "P": 30.973761998, "Na": 22.98976928, "Ca": 40.078, "Mg": 24.305,
               "S": 32.06, "Ba": 137.327, "Cl": 35.45}
MANGANESE_OXIDES = ("MnO", "MnO2", "Mn2O3", "Mn3O4", "MnO3", "Mn2O7")  # Table 2-1b
#: elements the schema reads (wt%); Mn and O are required, the others may be absent or blank (= not detected)
ELEMENTS = ("Mn", "O", "C", "Fe", "Al", "Si", "K", "Ti", "P", "Na", "Ca", "Mg", "S", "Ba", "Cl")
DEFAULT_SETTINGS = {"mn_o_ratio": "mean_of_ratios", "trace_wt_pct": 1.0, "total_tolerance_wt_pct": 2.0,
                    "mixture_pair": ["MnO2", "MnO"]}
MN_O_DEFINITIONS = ("mean_of_ratios", "ratio_of_means")


def formula_counts(formula: str) -> dict[str, int]:
    """Atom counts of a simple formula such as ``'Mn3O4'``."""
    out: dict[str, int] = {}
    for el, n in re.findall(r"([A-Z][a-z]?)(\d*)", formula):
        out[el] = out.get(el, 0) + (int(n) if n else 1)
    return out


def mass_fractions(formula: str) -> dict[str, float]:
    """Element mass fractions of a compound from atomic masses."""
    c = formula_counts(formula)
    total = sum(ATOMIC_MASS[e] * n for e, n in c.items())
    return {e: ATOMIC_MASS[e] * n / total for e, n in c.items()}


def stoichiometric_mn_o(formula: str) -> float:
    """Mn/O mass ratio of a manganese oxide Mn_xO_y: x M_Mn / (y M_O) (Table 2-1b)."""
    c = formula_counts(formula)
    return c["Mn"] * ATOMIC_MASS["Mn"] / (c["O"] * ATOMIC_MASS["O"])


def binary_mixture_fraction(ratio: float, oxide_a: str, oxide_b: str) -> float:
    """Mass fraction w of ``oxide_a`` in an a/b mixture whose Mn/O mass ratio is ``ratio``.

    Solves ratio = (w f_Mn,a + (1−w) f_Mn,b) / (w f_O,a + (1−w) f_O,b) for w (f: element mass fractions of each
    oxide). Values outside [0, 1] mean the ratio is outside the pair's range.
    """
    a, b = mass_fractions(oxide_a), mass_fractions(oxide_b)
    num = b["Mn"] - ratio * b["O"]
    den = ratio * (a["O"] - b["O"]) - a["Mn"] + b["Mn"]
    return num / den


def material_composition(spectra: pd.DataFrame, elements: list[str], settings: dict) -> dict:
    """One material's composition from its spectra (wt%): mean and CV of each element, the Mn/O mass ratio both
    ways (mean of per-spectrum ratios, ratio of mean fractions; ``mn_o_ratio`` picks the headline), the nearest
    and bracketing stoichiometric oxides (Table 2-1b) and the mixture fraction of ``mixture_pair``."""
    s, g = settings, spectra
    el = {e: mean_cv(g[e]) for e in elements}
    mor = mean_cv(g["Mn"] / g["O"])
    rom = el["Mn"]["mean"] / el["O"]["mean"]
    ratio = mor["mean"] if s["mn_o_ratio"] == "mean_of_ratios" else rom
    stoich = {ox: stoichiometric_mn_o(ox) for ox in MANGANESE_OXIDES}
    nearest = min(stoich, key=lambda ox: abs(np.log(stoich[ox] / ratio)))
    order = sorted(stoich, key=stoich.get)
    lo = [ox for ox in order if stoich[ox] <= ratio]
    hi = [ox for ox in order if stoich[ox] > ratio]
    bracket = (lo[-1], hi[0]) if lo and hi else None
    pa, pb = s["mixture_pair"]
    return {"n_spectra": len(g), "elements_wt_pct": el, "mn_o_mean_of_ratios": mor,
            "mn_o_ratio_of_means": rom, "mn_o_ratio": ratio, "mn_o_definition": s["mn_o_ratio"],
            "nearest_oxide": nearest,
            "bracketing_oxides": list(bracket) if bracket else None,
            "bracket_fraction_of_first": binary_mixture_fraction(ratio, *bracket) if bracket else None,
            "mixture_pair": [pa, pb], "mixture_fraction_of_first": binary_mixture_fraction(ratio, pa, pb)}


def check_spectra(df: pd.DataFrame, settings: dict) -> list[Flag]:
    """Refuse a spectrum without oxygen (Mn/O undefined: InputError naming the cell); flag a ``Total`` that differs
    from the sum of the elements, and fractions that do not sum to 100 wt%, beyond ``total_tolerance_wt_pct``."""
    flags = []
    for i in range(len(df)):
        if not df["O"].iloc[i] > 0:
            raise row_error(df, i, "O", "no oxygen in the spectrum: the Mn/O ratio is undefined",
                            expected="O > 0 wt%", got=df["O"].iloc[i])
        tot_calc = float(sum(df[e].iloc[i] or 0.0 for e in ELEMENTS))
        tot = df["Total"].iloc[i] if "Total" in df.columns else None
        where = f"{Path(df.attrs['file']).name} row {int(df['_row'].iloc[i])}"
        if tot is not None and np.isfinite(tot) and abs(tot - tot_calc) > settings["total_tolerance_wt_pct"]:
            flags.append(Flag("total_mismatch", where, f"Total {tot:g} wt% differs from the sum of the "
                              f"elements {tot_calc:.2f} wt% (an element column missing?)"))
        if abs(tot_calc - 100) > settings["total_tolerance_wt_pct"]:
            flags.append(Flag("not_normalised", where, f"element fractions sum to {tot_calc:.2f} wt%, "
                              "not 100 (fractions used as given)", level="info"))
    return flags


def spectra_table(df: pd.DataFrame) -> pd.DataFrame:
    """The spectra of one sheet as the result holds them: material, spectrum, every element (blank = 0 wt%),
    file and row."""
    out = df[["material", "spectrum", *ELEMENTS]].copy()
    out[list(ELEMENTS)] = out[list(ELEMENTS)].astype(float).fillna(0.0)
    out["file"] = df.attrs["file"]
    out["row"] = df["_row"].values
    return out
