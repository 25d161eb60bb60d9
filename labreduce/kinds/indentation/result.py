"""The result of a nano-indentation reduction: per-indent Oliver-Pharr results and per-material E and H (thesis
Section 2.3.4, Table 2-5), with its tables, figures, report sections, JSON and material properties."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.io import sha256
from labreduce.core.result import ReductionResult, flag_lines
from labreduce.kinds.indentation.figures import curves_figure, modulus_hardness_figure
from labreduce.kinds.indentation.reduction import (DEFAULT_SETTINGS, IndentResult, group_statistics,
                                                   material_groups, table_2_5_text)
from labreduce.kinds.materials import property_record


@dataclass
class IndentationResult(ReductionResult):
    """Nano-indentation reduction: per-indent Oliver-Pharr results and per-material means (Table 2-5)."""

    indents: list[IndentResult] = field(default_factory=list)
    curves: list[Any] = field(default_factory=list)

    def groups(self) -> list[dict]:
        """E, H and E_r (mean, CV) per material and nominal maximum load (:func:`group_statistics`)."""
        return group_statistics(self.indents)

    def material_values(self) -> dict[str, dict]:
        """Per material the group used for the material's E and H (:func:`material_groups`)."""
        return material_groups(self.groups(), self.settings.get("reference_load_mN",
                                                                DEFAULT_SETTINGS["reference_load_mN"]))

    def to_json(self) -> dict:
        groups = self.groups()
        return {"kind": self.kind, "settings": self.settings,
                "table_2_5": {m: {"E_GPa": table_2_5_text(g["E_GPa"]["mean"], g["E_GPa"]["cv"]),
                                  "H_GPa": table_2_5_text(g["H_GPa"]["mean"], g["H_GPa"]["cv"]),
                                  "nominal_load_mN": g["nominal_load_mN"], "n": g["n_valid"]}
                              for m, g in self.material_values().items()},
                "groups": groups, "indents": [r.row() for r in self.indents],
                "files": [str(f) for f in self.files], "flags": [f.to_dict() for f in self.flags]}

    def tables(self) -> dict[str, pd.DataFrame]:
        rows = []
        for g in self.groups():
            rows.append({"material": g["material"], "nominal_load_mN": g["nominal_load_mN"], "n_indents": g["n_indents"],
                         "n_valid": g["n_valid"], "E_GPa": g["E_GPa"]["mean"], "E_sd_GPa": g["E_GPa"]["sd"],
                         "E_cv": g["E_GPa"]["cv"], "H_GPa": g["H_GPa"]["mean"], "H_sd_GPa": g["H_GPa"]["sd"],
                         "H_cv": g["H_GPa"]["cv"], "E_over_H": g["E_over_H"]})
        return {"indentation_indents": pd.DataFrame([r.row() for r in self.indents]),
                "indentation_summary": pd.DataFrame(rows)}

    def table_2_5(self) -> pd.DataFrame:
        mv = self.material_values()
        return pd.DataFrame({"": ["E [GPa]", "H [GPa]", "max load [mN]", "indents"],
                             **{m: [table_2_5_text(g["E_GPa"]["mean"], g["E_GPa"]["cv"]),
                                    table_2_5_text(g["H_GPa"]["mean"], g["H_GPa"]["cv"]),
                                    f"{g['nominal_load_mN']:g}", f"{g['n_valid']} of {g['n_indents']}"]
                                for m, g in mv.items()}})

    def figures(self) -> dict:
        figs = {}
        mats = sorted({r.material for r in self.indents})
        for mat in mats:
            figs[f"indentation_curves_{mat}"] = curves_figure(self.indents, self.curves, mat)
        if self.indents:
            figs["indentation_E_H"] = modulus_hardness_figure(self.indents, mats)
        return figs

    def report_sections(self) -> list:
        s = {**DEFAULT_SETTINGS, **self.settings}
        blocks = [
            Paragraph("Each unloading branch is fitted with the Oliver-Pharr power law F = α (h − h_f)^m between "
                      f"{s['fit_lower'] * 100:.0f} % and {s['fit_upper'] * 100:.0f} % of F_max; S is its slope at "
                      f"h_max. Contact depth h_c = h_max − ε F_max/S with ε = {s['epsilon']:g}. Settings: "
                      f"k_ind = {s['k_ind']:g}, E_ind = {s['E_ind_GPa']:g} GPa, ν_ind = {s['nu_ind']:g}, "
                      f"ν = {s['nu']:g}, β = {s['beta']:g} (the thesis gives none of these; see docs/decisions.md)."),
            Equation("S = dF/dh |h_max = m α (h_max − h_f)^(m−1)", ""),
            Equation("E_r = (√π / 2) · S / √A", "2-1"),
            Equation("A = k_ind · h_c²", "2-2"),
            Equation("1/E_r = (1 − ν²)/E + (1 − ν_ind²)/E_ind", "2-3"),
            Equation("H = F_max / A", "2-4"),
            Table("Young's modulus and hardness by nano-indentation (format of Table 2-5; CV over valid indents)",
                  self.table_2_5()),
            Table("Every maximum load (valid indents; the material value uses the reference load "
                  f"{s['reference_load_mN']} mN)", self.tables()["indentation_summary"][
                ["material", "nominal_load_mN", "n_indents", "n_valid", "E_GPa", "E_cv", "H_GPa", "H_cv",
                 "E_over_H"]].round(3)),
            Table("Per-indent results (fit SE: from the unloading fit's stiffness error only)",
                  pd.DataFrame([r.row() for r in self.indents])[
                ["material", "indent", "nominal_load_mN", "h_max_nm", "S_N_m", "h_c_nm", "E_GPa", "E_fit_se_GPa",
                 "H_GPa", "H_fit_se_GPa", "m", "valid", "reasons"]].round(3)),
        ]
        n_bad = sum(not r.valid for r in self.indents)
        if n_bad:
            blocks.append(Paragraph(f"{n_bad} indent(s) excluded from the means (negative unloading slope, pop-in or "
                                    "failed fit); see the flags page."))
        for name, fig in self.figures().items():
            blocks.append(Figure(name.replace("_", " "), fig))
        return [Section("Nano-indentation (Oliver-Pharr)", blocks)]

    def report(self) -> str:
        s = {**DEFAULT_SETTINGS, **self.settings}
        n_ok = sum(r.valid for r in self.indents)
        lines = ["[[indentation reduction: Oliver-Pharr]]",
                 f"    files: {len(self.files)}   indents: {len(self.indents)} ({n_ok} valid)",
                 f"    k_ind = {s['k_ind']:g}, epsilon = {s['epsilon']:g}, beta = {s['beta']:g}, "
                 f"E_ind = {s['E_ind_GPa']:g} GPa, nu_ind = {s['nu_ind']:g}, nu = {s['nu']:g}",
                 "[[Table 2-5: material values]]"]
        for m, g in self.material_values().items():
            lines.append(f"    {m:<10} E = {table_2_5_text(g['E_GPa']['mean'], g['E_GPa']['cv'])} GPa   "
                         f"H = {table_2_5_text(g['H_GPa']['mean'], g['H_GPa']['cv'], 2)} GPa   "
                         f"E/H = {g['E_over_H']:.1f}   at {g['nominal_load_mN']:g} mN, "
                         f"{g['n_valid']} of {g['n_indents']} indents")
        lines.append("[[all loads]]")
        for g in self.groups():
            lines.append(f"    {g['material']:<10} {g['nominal_load_mN']:>6g} mN  {g['n_valid']:>3} of "
                         f"{g['n_indents']:<3} valid  E = {g['E_GPa']['mean']:.4g} GPa  H = {g['H_GPa']['mean']:.4g} GPa")
        return "\n".join(lines + flag_lines(self.flags))

    def summary_rows(self) -> list[dict]:
        return [{"material": m, "condition": f"{g['nominal_load_mN']:g} mN max load",
                 "n": g["n_valid"], "E_GPa": g["E_GPa"]["mean"], "E_cv": g["E_GPa"]["cv"],
                 "H_GPa": g["H_GPa"]["mean"], "H_cv": g["H_GPa"]["cv"]} for m, g in self.material_values().items()]

    def material_properties(self) -> dict[str, dict[str, dict]]:
        """Hardness, Young's modulus and reduced modulus [Pa] of each material, from the indents of the load that
        gives its value (the reference load), with the raw files' SHA-256 and the Oliver-Pharr constants used."""
        s = self.settings
        out = {}
        for mat, g in self.material_values().items():
            used = [i for i in self.indents if i.material == mat and i.name in g["indents"]
                    and abs(i.nominal_load_N * 1e3 - g["nominal_load_mN"]) < 1e-6]
            files = {f: sha256(f) for f in sorted({i.file for i in used})}
            method = (f"nano-indentation, Oliver-Pharr, {g['nominal_load_mN']:g} mN, k_ind={s.get('k_ind')}, "
                      f"E_ind={s.get('E_ind_GPa')} GPa, nu_ind={s.get('nu_ind')}, nu={s.get('nu')}")
            note = f"{g['n_valid']} valid of {g['n_indents']} indents"
            out[mat] = {q: property_record(g[key], 1e9, "Pa", "indentation", method, files, note)
                        for q, key in (("hardness", "H_GPa"), ("youngs_modulus", "E_GPa"),
                                       ("reduced_modulus", "E_r_GPa"))}
        return out
