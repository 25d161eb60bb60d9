"""The result of an EDX reduction: composition and Mn/O mass ratio per material against the stoichiometric
manganese oxides (thesis Section 2.3.1, Table 2-1), with its tables, figures, report sections, JSON and material
properties."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.io import sha256
from labreduce.core.result import ReductionResult, flag_lines
from labreduce.kinds.edx.figures import composition_figure
from labreduce.kinds.edx.reduction import (DEFAULT_SETTINGS, ELEMENTS, MANGANESE_OXIDES, material_composition,
                                           stoichiometric_mn_o)
from labreduce.kinds.materials import property_record


@dataclass
class EdxResult(ReductionResult):
    """EDX reduction: every spectrum (``spectra``, wt%) and per material the mean composition and Mn/O ratio
    against the stoichiometric manganese oxides (Table 2-1)."""

    spectra: pd.DataFrame = field(default_factory=pd.DataFrame)

    def elements(self) -> list[str]:
        return [e for e in ELEMENTS if e in self.spectra.columns and (self.spectra[e] > 0).any()]

    def material_values(self) -> dict[str, dict]:
        """Per material its composition (:func:`~labreduce.kinds.edx.reduction.material_composition`)."""
        s = {**DEFAULT_SETTINGS, **self.settings}
        return {mat: material_composition(g, self.elements(), s)
                for mat, g in self.spectra.groupby("material", sort=True)}

    def table_2_1a(self) -> pd.DataFrame:
        s = {**DEFAULT_SETTINGS, **self.settings}
        mv = self.material_values()
        rows = []
        for mat, v in mv.items():
            row = {"material": mat}
            for e, d in v["elements_wt_pct"].items():
                row[e] = "traces" if d["mean"] < s["trace_wt_pct"] else (
                    f"{d['mean']:.1f}% (CV={d['cv'] * 100:.0f}%)" if np.isfinite(d["cv"]) else f"{d['mean']:.1f}%")
            rows.append(row)
        return pd.DataFrame(rows)

    def table_2_1b(self) -> pd.DataFrame:
        mv = self.material_values()
        row = {m: round(v["mn_o_ratio"], 2) for m, v in mv.items()}
        row.update({ox: round(stoichiometric_mn_o(ox), 3) for ox in MANGANESE_OXIDES})
        return pd.DataFrame([{"": "Mn/O", **row}])

    def to_json(self) -> dict:
        return {"kind": self.kind, "settings": self.settings, "materials": self.material_values(),
                "stoichiometric_mn_o": {ox: stoichiometric_mn_o(ox) for ox in MANGANESE_OXIDES},
                "spectra": self.spectra.to_dict(orient="records"),
                "files": [str(f) for f in self.files], "flags": [f.to_dict() for f in self.flags]}

    def tables(self) -> dict[str, pd.DataFrame]:
        rows = []
        for m, v in self.material_values().items():
            rows.append({"material": m, "n_spectra": v["n_spectra"],
                         **{f"{e}_wt_pct": d["mean"] for e, d in v["elements_wt_pct"].items()},
                         **{f"{e}_sd_wt_pct": d["sd"] for e, d in v["elements_wt_pct"].items()},
                         "mn_o_mean_of_ratios": v["mn_o_mean_of_ratios"]["mean"],
                         "mn_o_mean_of_ratios_sd": v["mn_o_mean_of_ratios"]["sd"],
                         "mn_o_ratio_of_means": v["mn_o_ratio_of_means"], "nearest_oxide": v["nearest_oxide"]})
        return {"edx_spectra": self.spectra, "edx_summary": pd.DataFrame(rows),
                "edx_stoichiometric": self.table_2_1b()}

    def figures(self) -> dict:
        if self.spectra.empty:
            return {}
        return {"edx_composition": composition_figure(self.spectra, self.material_values(), self.elements())}

    def report_sections(self) -> list:
        s = {**DEFAULT_SETTINGS, **self.settings}
        mv = self.material_values()
        blocks = [Paragraph(f"Mean of {', '.join(str(v['n_spectra']) for v in mv.values())} spectra per material. "
                            f"Headline Mn/O ratio: {s['mn_o_ratio'].replace('_', ' ')} (both are tabulated). "
                            f"Elements below {s['trace_wt_pct']:g} wt% print as 'traces'."),
                  Equation("(Mn/O)_stoich = x M_Mn / (y M_O) for Mn_xO_y", ""),
                  Table("Element mass fractions (format of Table 2-1a)", self.table_2_1a()),
                  Table("Mn/O mass ratio against the stoichiometric oxides (Table 2-1b; oxides from atomic masses)",
                        self.table_2_1b())]
        for m, v in mv.items():
            txt = (f"{m}: Mn/O mean of ratios {v['mn_o_mean_of_ratios']['mean']:.3f} "
                   f"(SD {v['mn_o_mean_of_ratios']['sd']:.3f}), ratio of means {v['mn_o_ratio_of_means']:.3f}; "
                   f"nearest oxide {v['nearest_oxide']}")
            if v["bracketing_oxides"]:
                a, b = v["bracketing_oxides"]
                txt += f"; between {a} and {b} ({v['bracket_fraction_of_first'] * 100:.0f} wt% {a})"
            pa, pb = v["mixture_pair"]
            txt += f"; as a {pa}/{pb} mixture: {v['mixture_fraction_of_first'] * 100:.0f} wt% {pa}."
            blocks.append(Paragraph(txt))
        for name, fig in self.figures().items():
            blocks.append(Figure(name.replace("_", " "), fig))
        return [Section("EDX composition", blocks)]

    def report(self) -> str:
        lines = ["[[EDX reduction]]", f"    files: {len(self.files)}   spectra: {len(self.spectra)}"]
        for m, v in self.material_values().items():
            el = "  ".join(f"{e} {d['mean']:.2f}" for e, d in v["elements_wt_pct"].items())
            mor = v["mn_o_mean_of_ratios"]
            lines += [f"[[{m}: {v['n_spectra']} spectra, mean wt%]]", f"    {el}",
                      f"    Mn/O mean of ratios {mor['mean']:.3f} (SD {mor['sd']:.3f}); ratio of means "
                      f"{v['mn_o_ratio_of_means']:.3f}; headline ({v['mn_o_definition']}) {v['mn_o_ratio']:.3f}",
                      f"    nearest oxide {v['nearest_oxide']}; as {v['mixture_pair'][0]}/{v['mixture_pair'][1]} "
                      f"mixture: {v['mixture_fraction_of_first'] * 100:.0f} wt% {v['mixture_pair'][0]}"]
        lines.append("[[stoichiometric Mn/O]]")
        lines.append("    " + "  ".join(f"{ox} {stoichiometric_mn_o(ox):.3f}" for ox in MANGANESE_OXIDES))
        return "\n".join(lines + flag_lines(self.flags))

    def summary_rows(self) -> list[dict]:
        return [{"material": m, "n": v["n_spectra"], "mn_o_ratio": v["mn_o_ratio"],
                 "nearest_oxide": v["nearest_oxide"]} for m, v in self.material_values().items()]

    def material_properties(self) -> dict[str, dict[str, dict]]:
        """The headline Mn/O mass ratio [-] of each material (mean of ratios with its spread, or ratio of means),
        with the raw files' SHA-256 and the nearest oxide."""
        out = {}
        for mat, v in self.material_values().items():
            files = {str(f): sha256(f) for f in sorted(set(self.spectra.loc[self.spectra.material == mat, "file"]))}
            st = v["mn_o_mean_of_ratios"] if v["mn_o_definition"] == "mean_of_ratios" else \
                {"mean": v["mn_o_ratio_of_means"], "sd": float("nan"), "cv": float("nan"), "n": v["n_spectra"]}
            out[mat] = {"mn_o_ratio": property_record(st, 1.0, "", "edx", f"EDX, {v['mn_o_definition']}", files,
                                                      f"nearest oxide {v['nearest_oxide']}")}
        return out
