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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, row_error, find_workbooks
from labreduce.kinds.indentation.reduction import mean_cv
from labreduce.core.result import ReductionResult, merge_settings

ATOMIC_MASS = {"Mn": 54.938043, "O": 15.999, "Fe": 55.845, "C": 12.011, "Al": 26.9815384, "Si": 28.085,
               "K": 39.0983, "Ti": 47.867, "P": 30.973761998, "Na": 22.98976928, "Ca": 40.078, "Mg": 24.305,
               "S": 32.06, "Ba": 137.327, "Cl": 35.45}
MANGANESE_OXIDES = ("MnO", "MnO2", "Mn2O3", "Mn3O4", "MnO3", "Mn2O7")  # Table 2-1b
#: elements the schema reads (wt%); Mn and O are required, the others may be absent or blank (= not detected)
ELEMENTS = ("Mn", "O", "C", "Fe", "Al", "Si", "K", "Ti", "P", "Na", "Ca", "Mg", "S", "Ba", "Cl")

SCHEMA = WorkbookSchema(
    kind="edx",
    instructions="""One row per EDX spectrum: element mass fractions in wt% (the EDX software's 'Weight %').
Columns named by element symbol (Mn, O, C, Fe, ...). A blank or absent element means not detected (0 wt%).
An optional 'Total' column is checked against the sum.""",
    sheets=(Sheet("edx", description="element mass fractions per spectrum, wt%", unique=("material", "spectrum"),
                  columns=(Column("material", kind="str", required=False, blank_ok=True,
                                  description="material name, e.g. F-CLC (default: the workbook's file or "
                                              "folder name)"),
                           Column("spectrum", kind="str", description="spectrum label"),
                           *(Column(el, min=0, max=100, required=el in ("Mn", "O"), blank_ok=el not in ("Mn", "O"),
                                    default=None if el in ("Mn", "O") else 0.0, description=f"{el}, wt%")
                             for el in ELEMENTS),
                           Column("Total", min=0, max=200, required=False, blank_ok=True,
                                  description="total wt% as exported (checked)")),
                  example_rows=({"material": "F-CLC", "spectrum": "Spectrum 1", "Mn": 57.5, "O": 29.0, "C": 5.0,
                                 "Fe": 4.0, "Al": 1.5, "Si": 1.2, "K": 0.8, "Ti": 0.5, "P": 0.3, "Na": 0.2},)),),
)

STATISTICS_LABELS = {"mean", "average", "std deviation", "std. deviation", "standard deviation", "sd", "std",
                     "max", "min", "maximum", "minimum", "sum", "total"}
DEFAULT_SETTINGS = {"mn_o_ratio": "mean_of_ratios", "trace_wt_pct": 1.0, "total_tolerance_wt_pct": 2.0,
                    "mixture_pair": ["MnO2", "MnO"]}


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


@dataclass
class EdxResult(ReductionResult):
    spectra: pd.DataFrame = field(default_factory=pd.DataFrame)

    def elements(self) -> list[str]:
        return [e for e in ELEMENTS if e in self.spectra.columns and (self.spectra[e] > 0).any()]

    def material_values(self) -> dict[str, dict]:
        s = {**DEFAULT_SETTINGS, **self.settings}
        out = {}
        for mat, g in self.spectra.groupby("material", sort=True):
            el = {e: mean_cv(g[e]) for e in self.elements()}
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
            out[mat] = {"n_spectra": len(g), "elements_wt_pct": el, "mn_o_mean_of_ratios": mor,
                        "mn_o_ratio_of_means": rom, "mn_o_ratio": ratio, "mn_o_definition": s["mn_o_ratio"],
                        "nearest_oxide": nearest,
                        "bracketing_oxides": list(bracket) if bracket else None,
                        "bracket_fraction_of_first": binary_mixture_fraction(ratio, *bracket) if bracket else None,
                        "mixture_pair": [pa, pb], "mixture_fraction_of_first": binary_mixture_fraction(ratio, pa, pb)}
        return out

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
        import matplotlib.pyplot as plt

        if self.spectra.empty:
            return {}
        mv = self.material_values()
        els = self.elements()
        fig, axs = plt.subplots(1, 2, figsize=(8, 3.6), gridspec_kw={"width_ratios": [2, 1]})
        w = 0.8 / max(len(mv), 1)
        for k, (m, v) in enumerate(mv.items()):
            axs[0].bar(np.arange(len(els)) + k * w, [v["elements_wt_pct"][e]["mean"] for e in els], w,
                       yerr=[np.nan_to_num(v["elements_wt_pct"][e]["sd"]) for e in els], capsize=2, label=m)
            axs[1].plot(np.full(v["n_spectra"], k), (self.spectra.loc[self.spectra.material == m, "Mn"]
                                                     / self.spectra.loc[self.spectra.material == m, "O"]), "o", ms=3)
        axs[0].set_xticks(np.arange(len(els)) + w * (len(mv) - 1) / 2, els)
        axs[0].set_ylabel("mass fraction [wt%]")
        axs[0].set_xlabel("element [-]")
        axs[0].legend(fontsize=8)
        for ox in MANGANESE_OXIDES:
            r = stoichiometric_mn_o(ox)
            if 1.5 < r < 3.6:
                axs[1].axhline(r, lw=0.6, ls="--", color="grey")
                axs[1].text(len(mv) - 0.5, r, ox, fontsize=7, va="bottom")
        axs[1].set_xticks(range(len(mv)), list(mv))
        axs[1].set_xlim(-0.5, len(mv) - 0.2)
        axs[1].set_ylabel("Mn/O mass ratio per spectrum [-]")
        axs[1].set_xlabel("material [-]")
        fig.tight_layout()
        return {"edx_composition": fig}

    def report_sections(self) -> list:
        from labreduce.reports import Equation, Figure, Paragraph, Section, Table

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
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)

    def summary_rows(self) -> list[dict]:
        return [{"material": m, "n": v["n_spectra"], "mn_o_ratio": v["mn_o_ratio"],
                 "nearest_oxide": v["nearest_oxide"]} for m, v in self.material_values().items()]


def reduce_edx(path: str | Path, **settings) -> EdxResult:
    """Reduce EDX spectra workbooks (an .xlsx, a folder holding ``edx.csv``, or a folder of them)."""
    s, unknown = merge_settings(settings, DEFAULT_SETTINGS, "edx")
    if s["mn_o_ratio"] not in ("mean_of_ratios", "ratio_of_means"):
        raise InputError("unknown Mn/O ratio definition", field="mn_o_ratio",
                         expected="mean_of_ratios or ratio_of_means", got=s["mn_o_ratio"])
    result = EdxResult(kind="edx", settings=s, flags=unknown)
    frames = []
    for f in find_workbooks(path, SCHEMA, "EDX"):
        wb = read_workbook(f, SCHEMA)
        result.files.extend(wb.files)
        result.flags.extend(wb.flags)
        df = wb["edx"]
        # EDX software appends statistics rows (Mean, Std. deviation, Max., Min.) to its spectrum tables
        stat = df["spectrum"].astype(str).str.strip().str.lower().str.rstrip(".").isin(STATISTICS_LABELS)
        if stat.any():
            result.flags.append(Flag("statistics_rows_skipped", Path(df.attrs["file"]).name,
                                     "rows " + ", ".join(str(int(x)) for x in df.loc[stat, "_row"]) +
                                     " are the export's own statistics (" + ", ".join(df.loc[stat, "spectrum"]) +
                                     "), not spectra; skipped", level="info"))
            attrs = dict(df.attrs)
            df = df[~stat].reset_index(drop=True)
            df.attrs.update(attrs)
        if df["material"].isna().any():
            f = Path(f)
            name = f.stem if f.is_file() else f.name
            if Path(path).resolve() == f.resolve() and f.is_dir():
                name = "?"
            result.flags.append(Flag("material_from_name", Path(df.attrs["file"]).name,
                                     f"no material column/value: spectra grouped as '{name}'", level="info"))
            df["material"] = df["material"].fillna(name)
        for i in range(len(df)):
            if not df["O"].iloc[i] > 0:
                raise row_error(df, i, "O", "no oxygen in the spectrum: the Mn/O ratio is undefined",
                                expected="O > 0 wt%", got=df["O"].iloc[i])
            tot_calc = float(sum(df[e].iloc[i] or 0.0 for e in ELEMENTS))
            tot = df["Total"].iloc[i] if "Total" in df.columns else None
            where = f"{Path(df.attrs['file']).name} row {int(df['_row'].iloc[i])}"
            if tot is not None and np.isfinite(tot) and abs(tot - tot_calc) > s["total_tolerance_wt_pct"]:
                result.flags.append(Flag("total_mismatch", where, f"Total {tot:g} wt% differs from the sum of the "
                                         f"elements {tot_calc:.2f} wt% (an element column missing?)"))
            if abs(tot_calc - 100) > s["total_tolerance_wt_pct"]:
                result.flags.append(Flag("not_normalised", where, f"element fractions sum to {tot_calc:.2f} wt%, "
                                         "not 100 (fractions used as given)", level="info"))
        out = df[["material", "spectrum", *ELEMENTS]].copy()
        out[list(ELEMENTS)] = out[list(ELEMENTS)].astype(float).fillna(0.0)
        out["file"] = df.attrs["file"]
        out["row"] = df["_row"].values
        frames.append(out)
    result.spectra = pd.concat(frames, ignore_index=True)
    result.spectra["Mn_O"] = result.spectra["Mn"] / result.spectra["O"]
    return result
