"""Sensitivity of a PBM case to its open modelling choices (issue 20): one run per alternative, the effect of
each on mass lost, make-ups and their times, bed d32, debris d32 and the jet / bubbling-bed / cyclone shares.

Each alternative is a named edit of the flowsheet mapping (:data:`ALTERNATIVES`: the option, its default and the
alternative, and where each comes from: thesis equation, literature or "choice"). The baseline and every
alternative run at the same numerics (converged by default), so the differences are the model's, not the grid's.

    from labreduce.pbm import sensitivity
    s = sensitivity.run("cfb-3", t_days=10)
    print(s.report())
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.result import ReductionResult
from labreduce.pbm import cases, config, numerics
from labreduce.pbm.model import build, run as run_model
from labreduce.reports import Figure, Paragraph, Section, Table


@dataclass(frozen=True)
class Alternative:
    """One open choice: ``path`` into the flowsheet mapping (``section.key`` or ``units[0].key``), default and
    alternative values, and the source of each."""

    name: str
    path: str
    default: object
    alternative: object
    source: str


ALTERNATIVES = (
    Alternative("debris beta normalisation", "model.debris_beta_norm", "gamma", "factorial",
                config.MODEL_CHOICES["debris_beta_norm"][1]),
    Alternative("u_mf per step or fixed", "model.u_mf", "recomputed", "fixed", config.MODEL_CHOICES["u_mf"][1]),
    Alternative("u_sup Q/A or printed", "model.u_sup", "flow", "printed", config.MODEL_CHOICES["u_sup"][1]),
    Alternative("gas temperature", "gas.T_K", 298.15, 293.15,
                "choice: 25 °C (air properties of labreduce.physics) against 20 °C; the thesis states none"),
    Alternative("Choi's constant a", "units[0].choi_a", 1.0, 4.0,
                "choice: a = 1 in Eq 6-64 (undefined in the thesis) against a = 4 m^-1 (a freeboard decay "
                "constant of the order Wen & Chen 1982 use; assumption, the original paper was not checked)"),
    Alternative("hydrodynamics update", "simulation.hydrodynamics", "step", "segment",
                "thesis §6.2.5 (u_mf, h_bed, X_jet every step) against once per schedule segment (choice)"),
    Alternative("transition intercepts", "simulation.subtract_intercepts", False, True,
                "Eqs 6-43/6-69 as printed, gated at u_jet,0 and u_cyc,0 against b_jet, b_cyc subtracted (choice)"),
)
OUTCOMES = ("mass_lost_kg", "n_makeups", "first_makeup_days", "bed_d32_um", "debris_d32_um", "jet_share",
            "bubbling_bed_share", "cyclone_share")


def _set(raw: dict, path: str, value) -> None:
    if path.startswith("units["):
        i = int(path[6:path.index("]")])
        raw["units"][i][path.split(".", 1)[1]] = value
        return
    sec, key = path.split(".", 1)
    raw.setdefault(sec, {})[key] = value


def outcomes(res) -> dict:
    """The outcomes a conclusion may hang on, of one run."""
    att = res.attrition
    tot = sum(att.values()) or math.nan
    d = res.bed_sizes
    m = res.bed_m
    fine = d < res.model.kernels.d_max_debris
    debris_d32 = float(m[fine].sum() / (m[fine] / d[fine]).sum() * 1e6) if m[fine].sum() > 0 else math.nan
    return {"mass_lost_kg": res.mass_lost, "n_makeups": res.n_makeups,
            "first_makeup_days": res.makeups[0][0] / 86400.0 if res.makeups else math.nan,
            "bed_d32_um": res.bed_d32_um, "debris_d32_um": debris_d32, "jet_share": att["jet"] / tot,
            "bubbling_bed_share": att["bubbling_bed"] / tot, "cyclone_share": att["cyclone"] / tot}


def _run_raw(raw: dict, numerics_name: str, t_days, n_classes):
    cfg = config.parse(raw)
    numerics.apply(cfg, numerics_name)
    return run_model(build(cfg, n_classes=n_classes), t_days=t_days)


@dataclass
class SensitivityResult:
    """Baseline and per-alternative outcomes, and their relative effects."""

    case: str
    numerics: str
    t_days: float
    baseline: dict
    rows: list = field(default_factory=list)

    def table(self) -> pd.DataFrame:
        out = []
        for r in self.rows:
            row = {"choice": r["name"], "default": str(r["default"]), "alternative": str(r["alternative"])}
            for k in OUTCOMES:
                row[k] = r["outcomes"][k]
                row[f"{k}_change_pct"] = r["change_pct"][k]
            out.append(row)
        return pd.DataFrame(out)

    def to_json(self) -> dict:
        return {"case": self.case, "numerics": self.numerics, "t_days": self.t_days, "baseline": self.baseline,
                "alternatives": self.rows}

    def report(self) -> str:
        lines = [f"PBM sensitivity of {self.case} ({self.t_days:g} days, {self.numerics} numerics) to its open "
                 "modelling choices; change against the baseline [%]:",
                 f"  {'choice':<28} {'alternative':<12} {'lost':>8} {'make-ups':>9} {'1st mk-up':>9} {'bed d32':>8} "
                 f"{'debris d32':>10} {'jet':>7} {'bb':>7} {'cyclone':>8}"]
        for r in self.rows:
            c = r["change_pct"]
            lines.append(f"  {r['name']:<28} {str(r['alternative']):<12} {_pct(c['mass_lost_kg'])} "
                         f"{r['outcomes']['n_makeups']:>6d} ({self.baseline['n_makeups']}) "
                         f"{_pct(c['first_makeup_days'])} {_pct(c['bed_d32_um'])} {_pct(c['debris_d32_um'], 10)} "
                         f"{_pct(c['jet_share'], 7)} {_pct(c['bubbling_bed_share'], 7)} {_pct(c['cyclone_share'])}")
        b = self.baseline
        lines.append(f"  baseline: lost {b['mass_lost_kg']:.5g} kg, {b['n_makeups']} make-up(s), bed d32 "
                     f"{b['bed_d32_um']:.2f} um, debris d32 {b['debris_d32_um']:.2f} um")
        return "\n".join(lines)

    def figure(self):
        """Tornado chart: per outcome, the alternatives sorted by the size of their effect."""
        import matplotlib  # heavy: loaded only when the chart is drawn
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        shown = ("mass_lost_kg", "first_makeup_days", "bed_d32_um", "debris_d32_um", "jet_share", "cyclone_share")
        fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
        for ax, k in zip(axes.ravel(), shown):
            vals = [(r["name"], r["change_pct"][k]) for r in self.rows]
            vals = sorted(vals, key=lambda v: abs(v[1]) if np.isfinite(v[1]) else -1.0)
            ax.barh([v[0] for v in vals], [v[1] if np.isfinite(v[1]) else 0.0 for v in vals],
                    color=["tab:red" if v[1] > 0 else "tab:blue" for v in vals])
            ax.axvline(0, color="k", lw=0.6)
            ax.set_title(k.replace("_", " "), fontsize=9)
            ax.set_xlabel("change against the baseline [%]", fontsize=8)
            ax.tick_params(labelsize=7)
        fig.suptitle(f"{self.case}: effect of each open modelling choice ({self.t_days:g} days)")
        fig.tight_layout()
        return fig


class SensitivityReport(ReductionResult):
    """A :class:`SensitivityResult` as a report document (``render_result_report``): the section "Open modelling
    choices" with the table of effects, the sources and the tornado chart."""

    def __init__(self, res: SensitivityResult):
        super().__init__(kind="pbm_sensitivity", settings={"case": res.case, "numerics": res.numerics,
                                                            "t_days": res.t_days})
        self.res = res

    def to_json(self):
        return self.res.to_json()

    def tables(self):
        return {"sensitivity": self.res.table()}

    def figures(self):
        return {"tornado": self.res.figure()}

    def report_sections(self):
        r = self.res
        src = pd.DataFrame([{"choice": a["name"], "option": a["option"], "default": str(a["default"]),
                             "alternative": str(a["alternative"]), "source": a["source"]} for a in r.rows])
        eff = pd.DataFrame([{"choice": a["name"], **{k: a["change_pct"][k] for k in OUTCOMES}} for a in r.rows])
        return [Section("Open modelling choices", [
            Paragraph(f"{r.case}, {r.t_days:g} days, {r.numerics} numerics: one run per alternative, every other "
                      "choice at its default. Changes are relative to the baseline run, in %."),
            Table("The choices and their sources", src),
            Table("Effect of each alternative [%]", eff),
            Figure("Tornado chart of the effects", self.figures()["tornado"])])]

    def report(self):
        return self.res.report()


def _pct(x, w: int = 8) -> str:
    return f"{'n/a':>{w}}" if not np.isfinite(x) else f"{x:>+{w}.2f}"


def _change(a: float, b: float) -> float:
    if not (np.isfinite(a) and np.isfinite(b)) or b == 0:
        return 0.0 if a == b else math.nan
    return 100.0 * (a - b) / abs(b)


def run(case: str, t_days: float | None = None, numerics_name: str = "converged", n_classes: int | None = None,
        alternatives=ALTERNATIVES, progress=None) -> SensitivityResult:
    """Run ``case`` once with its defaults and once per alternative (same numerics)."""
    raw0 = cases.get_case(case)
    bar = progress(total=len(alternatives) + 1, desc=f"sensitivity {case}", unit="run") if progress else None
    base = outcomes(_run_raw(copy.deepcopy(raw0), numerics_name, t_days, n_classes))
    if bar is not None:
        bar.update(1)
    rows = []
    for alt in alternatives:
        raw = copy.deepcopy(raw0)
        _set(raw, alt.path, alt.alternative)
        o = outcomes(_run_raw(raw, numerics_name, t_days, n_classes))
        rows.append({"name": alt.name, "option": alt.path, "default": alt.default, "alternative": alt.alternative,
                     "source": alt.source, "outcomes": o, "change_pct": {k: _change(o[k], base[k]) for k in OUTCOMES}})
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    days = t_days if t_days is not None else raw0["simulation"]["t_days"]
    return SensitivityResult(case, numerics_name, float(days), base, rows)
