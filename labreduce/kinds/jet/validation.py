"""Validation of kernels against a measured final bed PSD (thesis §6.3.1): run the FB model over the jet
campaign's operating history from the measured initial PSD and compare the predicted final PSD with the measured
one: errors of Eq 6-77 on d_av and d_Saut, and the whole-curve measure max |ΔQ3|.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.pbm import cases
from labreduce.pbm.model import build, rebin_fractions, run
from labreduce.readers.psd import bed_psd_classes


def relative_error_percent(d_exp: float, d_sim: float) -> float:
    """e = |d_exp − d_sim| / d_exp × 100 (Eq 6-77)."""
    return abs(d_exp - d_sim) / d_exp * 100.0


def class_mid_um(edges_um) -> np.ndarray:
    e = np.asarray(edges_um, float)
    return 0.5 * (e[1:] + e[:-1])


def d_av_um(edges_um, x) -> float:
    """Mass-mean size Σ x_i d_i (the thesis's "average particle size", Eq 6-52) at class midpoints."""
    x = np.asarray(x, float) / np.sum(x)
    return float((x * class_mid_um(edges_um)).sum())


def d_saut_um(edges_um, x) -> float:
    """Sauter diameter 1 / Σ (x_i / d_i) at class midpoints."""
    x = np.asarray(x, float) / np.sum(x)
    return float(1.0 / (x / class_mid_um(edges_um)).sum())


def max_abs_dq3(x_a, x_b) -> float:
    """Largest absolute difference of the cumulative undersize Q3 at the class edges [percentage points]."""
    qa = np.cumsum(np.asarray(x_a, float) / np.sum(x_a))
    qb = np.cumsum(np.asarray(x_b, float) / np.sum(x_b))
    return float(np.max(np.abs(qa - qb)) * 100.0)


def history_from_jet_workbook(path) -> tuple[list[dict], dict]:
    """Operating history (schedule segments) and set-up of a jet-campaign workbook (sheets weighings, setup,
    materials of the ``jet`` experiment kind).

    Each weighing row describes the condition of the interval ending at it (phase porous or jet with u_jet,
    d_or). Consecutive rows with the same condition form a segment; the porous-base flow is the set-up total
    flow minus the jet flow (Table 5-3: Q_pb = Q_tot − Q_jet)."""
    from labreduce.kinds.jet.kind import SCHEMA
    from labreduce.readers.workbook import read_workbook

    wb = read_workbook(Path(path), SCHEMA)
    w = wb.sheets["weighings"].sort_values("timestamp").reset_index(drop=True)
    s = wb.sheets["setup"].iloc[0]
    mats = wb.sheets["materials"]
    mat = mats[mats["material"] == s["material"]]
    rho_p = float(mat["density_kg_m3"].iloc[0]) if len(mat) else 3300.0
    d_bed = float(s["d_bed_m"])
    area = math.pi * d_bed ** 2 / 4
    q_tot = float(s["q_tot_m3_s"]) if np.isfinite(s["q_tot_m3_s"]) else float(s["u_sup_m_s"]) * area
    n_or = int(s.get("n_or", 1) or 1)
    t0 = w["timestamp"].iloc[0]
    segs = []
    prev_t = 0.0
    for i in range(1, len(w)):
        r = w.iloc[i]
        t = (r["timestamp"] - t0).total_seconds() / 86400.0
        if r["phase"] == "jet":
            u = float(r["u_jet_m_s"])
            d = float(r["d_or_mm"]) * 1e-3
        else:
            u, d = 0.0, 0.005
        q_jet = n_or * u * math.pi * d ** 2 / 4
        q_pb = max(q_tot - q_jet, 0.0)
        key = (u, d, round(q_pb, 12))
        if segs and segs[-1]["_key"] == key:
            segs[-1]["t_end_days"] = t
        else:
            segs.append({"t_start_days": prev_t, "t_end_days": t, "u_jet": u, "d_or": d, "q_pb": q_pb, "_key": key})
        prev_t = t
    for sg in segs:
        sg.pop("_key")
    setup = {"m_bed0_kg": float(s["m_bed0_kg"]), "d_bed_m": d_bed, "h_tot_m": float(s["h_tot_m"]),
             "T_K": float(s["T_C"]) + 273.15, "P_Pa": float(s["P_Pa"]), "gas": str(s["gas"]), "n_or": n_or,
             "rho_p": rho_p, "material": str(s["material"]), "q_tot_m3_s": q_tot,
             "t_days": segs[-1]["t_end_days"] if segs else 0.0}
    if not segs:
        raise InputError("the weighings sheet needs at least two rows to give a history", file=path,
                         sheet="weighings")
    return segs, setup


@dataclass
class ValidationResult:
    """Predicted against measured final bed PSD."""

    edges_um: np.ndarray
    x_initial: np.ndarray
    x_final_measured: np.ndarray
    x_final_predicted: np.ndarray
    run: object
    history: list
    files: dict

    @property
    def errors(self) -> dict:
        e = self.edges_um
        m, p = self.x_final_measured, self.x_final_predicted
        dav_e, dav_s = d_av_um(e, m), d_av_um(e, p)
        ds_e, ds_s = d_saut_um(e, m), d_saut_um(e, p)
        return {"d_av_exp_um": dav_e, "d_av_sim_um": dav_s, "e_d_av_percent": relative_error_percent(dav_e, dav_s),
                "d_saut_exp_um": ds_e, "d_saut_sim_um": ds_s,
                "e_d_saut_percent": relative_error_percent(ds_e, ds_s),
                "d_av_initial_um": d_av_um(e, self.x_initial), "d_saut_initial_um": d_saut_um(e, self.x_initial),
                "max_abs_dQ3_percent": max_abs_dq3(m, p)}

    def to_json(self) -> dict:
        return {"validation": self.errors, "run": self.run.to_json(), "history_segments": len(self.history),
                "files": self.files}

    def report(self) -> str:
        e = self.errors
        return (f"PBM validation against the measured final bed PSD ({len(self.history)} history segments, "
                f"{self.run.t_end_s / 86400:.4g} days, {len(self.edges_um) - 1} classes)\n"
                f"  d_av:   measured {e['d_av_exp_um']:.2f} um, predicted {e['d_av_sim_um']:.2f} um, "
                f"e = {e['e_d_av_percent']:.2f} % (Eq 6-77)\n"
                f"  d_Saut: measured {e['d_saut_exp_um']:.2f} um, predicted {e['d_saut_sim_um']:.2f} um, "
                f"e = {e['e_d_saut_percent']:.2f} %\n"
                f"  max |dQ3| = {e['max_abs_dQ3_percent']:.2f} percentage points\n"
                f"  mass balance relative error {self.run.mass_balance_rel_error:.1e}")

    def figure(self):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        e = self.edges_um[1:]
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        for x, lab, st in ((self.x_initial, "initial (measured)", ":"), (self.x_final_measured,
                                                                         "final (measured)", "-"),
                           (self.x_final_predicted, "final (PBM)", "--")):
            ax.plot(e, np.cumsum(x) / np.sum(x) * 100, st, label=lab)
        ax.set_xscale("log")
        ax.set_xlabel("particle size [um]")
        ax.set_ylabel("cumulative volume Q3 [%]")
        er = self.errors
        ax.set_title(f"e(d_av) {er['e_d_av_percent']:.1f} %, e(d_Saut) {er['e_d_saut_percent']:.1f} %, "
                     f"max|dQ3| {er['max_abs_dQ3_percent']:.1f} pp", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        return fig

    def report_section(self):
        """A section for the jet report (labreduce.reports document model)."""
        from labreduce.reports import Equation, Figure, Paragraph, Section, Table

        e = self.errors
        df = pd.DataFrame([{"quantity": "d_av [um]", "measured": e["d_av_exp_um"], "PBM": e["d_av_sim_um"],
                            "e [%]": e["e_d_av_percent"]},
                           {"quantity": "d_Saut [um]", "measured": e["d_saut_exp_um"], "PBM": e["d_saut_sim_um"],
                            "e [%]": e["e_d_saut_percent"]},
                           {"quantity": "max |dQ3| [pp]", "measured": float("nan"), "PBM": float("nan"),
                            "e [%]": e["max_abs_dQ3_percent"]}])
        return Section("PBM validation of the kernels (thesis 6.3.1)", [
            Paragraph(f"The FB population balance model was run over the campaign's operating history "
                      f"({len(self.history)} segments, {self.run.t_end_s / 86400:.4g} days) from the measured "
                      f"initial bed PSD on its {len(self.edges_um) - 1} laser-diffraction classes, with the "
                      f"kernels {self.run.model.kernel_source}."),
            Equation("e = |d_exp - d_sim| / d_exp x 100", "6-77"),
            Table("Predicted against measured final bed PSD", df),
            Figure("Cumulative bed PSD: initial, measured final and PBM final", self.figure())])


def validate(initial_psd, final_psd, history, kernels=None, *, scheme: str = "fast", dt: float | None = None,
             kernel_source: str | None = None, progress=None) -> ValidationResult:
    """Run the validation: FB with the history's set-up, on the initial PSD's classes."""
    e_i, x_i = bed_psd_classes(initial_psd)
    e_f, x_f = bed_psd_classes(final_psd)
    if len(e_f) != len(e_i) or not np.allclose(e_f, e_i, rtol=1e-6):
        x_f = rebin_fractions(e_f, x_f, e_i)
    segs, setup = history_from_jet_workbook(history)
    raw = cases.validation_case()
    raw["simulation"].update({"edges_um": [float(v) for v in e_i], "n_classes": len(e_i) - 1,
                              "t_days": setup["t_days"], "psd_times_days": []})
    raw["initial_psd"] = {"mass_kg": setup["m_bed0_kg"], "kind": "table", "edges_um": [float(v) for v in e_i],
                          "fractions": [float(v) for v in x_i]}
    raw["material"].update({"rho_p": setup["rho_p"], "name": setup["material"]})
    raw["gas"] = {"name": setup["gas"], "T_K": setup["T_K"], "P_Pa": setup["P_Pa"]}
    raw["units"][0].update({"d_bed": setup["d_bed_m"], "h_tot": setup["h_tot_m"], "n_or": setup["n_or"]})
    raw["schedule"] = segs
    from labreduce.pbm.config import parse

    cfg = parse(raw)
    model = build(cfg, kernels, kernel_source=kernel_source)
    res = run(model, scheme=scheme, dt=dt or (60.0 if scheme == "fast" else 0.5), progress=progress)
    pred = res.bed_m / res.bed_m.sum()
    return ValidationResult(e_i, x_i, x_f, pred, res, segs,
                            {"initial_psd": str(initial_psd), "final_psd": str(final_psd), "history": str(history)})


def _history_material(workbook) -> str | None:
    """The material of a jet workbook (its ``setup`` sheet), whose campaign kernels the validation uses."""
    from labreduce.kinds.jet.kind import SCHEMA
    from labreduce.readers.workbook import read_workbook

    setup = read_workbook(workbook, SCHEMA).get("setup")
    return None if setup is None or setup.empty else str(setup["material"].iloc[0])


def campaign_hook(campaign, out, results=None, report: bool = True) -> dict | None:
    """``labreduce run`` hook body (register it with ``labreduce.campaign.run.register_campaign_hook``): when the jet
    campaign folder has ``bed_psd/initial.csv`` and ``bed_psd/final.csv`` and a jet workbook, run the validation
    with ``<out>/kernels.json`` (written by the kernels hook) or the thesis Table 6-2 set, and write
    ``<out>/pbm_validation/`` (validation.json, validation_psd.png, validation_psd.csv)."""
    from labreduce.core.io import save_figure, write_csv, write_json

    jet = Path(campaign) / "jet"
    ini, fin = jet / "bed_psd" / "initial.csv", jet / "bed_psd" / "final.csv"
    books = sorted(p for p in jet.glob("*.xlsx") if not p.name.startswith("~$")) if jet.is_dir() else []
    if not (ini.is_file() and fin.is_file() and books):
        return None
    kernels, src = None, "thesis Table 6-2"
    kfile = Path(out) / "kernels.json"
    if kfile.is_file():
        try:
            from labreduce import kernels as kmod
            from labreduce.pbm.kernels import from_kernel_set

            kernels, _ = from_kernel_set(kmod.load(kfile), material=_history_material(books[0]))
            src = f"campaign kernels ({kfile.name})"
        except InputError as e:  # campaign kernels unusable for the model: fall back to the thesis set, say so
            kernels, src = None, f"thesis Table 6-2 (campaign kernels not usable: {e})"
    if kernels is None:
        from labreduce.pbm.kernels import thesis_kernels

        kernels = thesis_kernels("table6-2")
    v = validate(ini, fin, books[0], kernels, scheme="fast", dt=60.0, kernel_source=src)
    dest = Path(out) / "pbm_validation"
    dest.mkdir(parents=True, exist_ok=True)
    doc = v.to_json()
    doc["run"].pop("wall_s", None)  # a measurement of this machine, not a result: reruns stay identical
    write_json(dest / "validation.json", doc)
    save_figure(v.figure(), dest / "validation_psd.png")
    e = v.edges_um
    write_csv(dest / "validation_psd.csv", pd.DataFrame({"size_lo_um": e[:-1], "size_hi_um": e[1:],
                                                         "initial": v.x_initial, "final_measured": v.x_final_measured,
                                                         "final_pbm": v.x_final_predicted}))
    return {"pbm_validation": {**v.errors, "path": dest.relative_to(out).as_posix(), "kernels": src}}
