"""Validation of kernels against a measured final bed PSD (thesis §6.3.1): run the FB model over the jet
campaign's operating history from the measured initial PSD and compare the predicted final PSD with the measured
one: errors of Eq 6-77 on d_av and d_Saut, and the whole-curve measure max |ΔQ3|.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labreduce.kinds.jet import figures, report
from labreduce.kinds.jet.schema import read_jet_workbook
from labreduce.pbm import cases, parse, run_config
from labreduce.pbm.model import rebin_fractions
from labreduce.physics import fluidisation as fl
from labreduce.readers.psd import bed_psd_classes

POROUS_D_OR_M = 0.005  # orifice size the PBM is given for porous-base segments (u_jet = 0: no jet flow)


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


def is_synthetic_psd(path) -> bool:
    """True when a bed-PSD file's comment header says SYNTHETIC (model output plus noise, as the bundled example
    final PSD): such a comparison is a check of the pipeline, never a validation (issue 21)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            for line in f:
                if not line.lstrip().startswith("#"):
                    break
                if "synthetic" in line.lower():
                    return True
    except OSError:
        return False
    return False


def history_from_jet_workbook(path) -> tuple[list[dict], dict]:
    """Operating history (schedule segments) and set-up of a jet-campaign workbook (read and validated by
    :func:`labreduce.kinds.jet.schema.read_jet_workbook`).

    Each weighing row describes the condition of the interval ending at it (phase porous or jet with u_jet,
    d_or). Consecutive rows with the same condition form a segment; the porous-base flow is the set-up total
    flow minus the jet flow (Table 5-3: Q_pb = Q_tot − Q_jet)."""
    book = read_jet_workbook(path)
    w, s = book.weighings, book.setup
    q_tot = s.total_flow()
    segs = []
    prev_t = 0.0
    for i in range(1, len(w)):
        r = w.iloc[i]
        t = r["t_s"] / 86400.0
        u, d = (float(r["u_jet"]), float(r["d_or"])) if r["phase"] == "jet" else (0.0, POROUS_D_OR_M)
        q_pb = max(q_tot - fl.orifice_flow(u, d, s.n_or), 0.0)
        key = (u, d, round(q_pb, 12))
        if segs and segs[-1]["_key"] == key:
            segs[-1]["t_end_days"] = t
        else:
            segs.append({"t_start_days": prev_t, "t_end_days": t, "u_jet": u, "d_or": d, "q_pb": q_pb, "_key": key})
        prev_t = t
    for sg in segs:
        sg.pop("_key")
    setup = {"m_bed0_kg": s.m_bed0, "d_bed_m": s.d_bed, "h_tot_m": s.h_tot, "T_K": s.T, "P_Pa": s.P, "gas": s.gas,
             "n_or": s.n_or, "rho_p": s.rho_p, "material": s.material, "q_tot_m3_s": q_tot,
             "t_days": segs[-1]["t_end_days"]}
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
    def synthetic(self) -> bool:
        """The final PSD is marked synthetic: the errors check the pipeline, they validate nothing."""
        return is_synthetic_psd(self.files.get("final_psd", ""))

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
        """Cumulative bed PSDs: initial, measured final and PBM final."""
        return figures.figure_validation_psd(self)

    def report_section(self):
        """A section for the jet report."""
        return report.validation_section(self)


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
    res = run_config(parse(raw), kernels, scheme=scheme, dt=dt or (60.0 if scheme == "fast" else 0.5),
                     progress=progress, kernel_source=kernel_source)
    pred = res.bed_m / res.bed_m.sum()
    return ValidationResult(e_i, x_i, x_f, pred, res, segs,
                            {"initial_psd": str(initial_psd), "final_psd": str(final_psd), "history": str(history)})


def history_material(workbook) -> str:
    """The material of a jet workbook (its ``setup`` sheet), whose campaign kernels the validation uses."""
    return read_jet_workbook(workbook).setup.material
