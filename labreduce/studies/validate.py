"""Validation of the PBM against EXP 1 that is not circular (thesis §6.3.1, Figs 6-11/6-12, Eq 6-77).

The kernels come from the same rig, so the thesis validates on what they were not fitted to: the loss-rate
*history* (transients, conditioning phases, the whole 67 days; Fig 6-11) and the bed mean sizes before and after.
Here:

- the predicted loss rate of every weighing interval, Ṙ = Δm_lost / (m_bed Δt) on the bed-mass basis of the jet
  kind (Eqs 5-12/5-13, bed mass at the closing weighing), against the weighings reduced by the jet kind
  (:func:`labreduce.kinds.jet.reduction.reduce_workbook`), per interval and per condition segment;
- the predicted final bed d_av (Σ x d) and d_Saut (1/Σ x/d) at class midpoints, with their 5-95 % bands from the
  kernel covariance (:mod:`labreduce.studies.sampling`);
- Eq 6-77, e = |d_exp − d_sim| / d_exp × 100, against a measured final PSD when one is given.

A final PSD whose file header says SYNTHETIC (the bundled example: the model's own output plus noise) is a check
of the pipeline, never a validation: every output, figure and report says so.
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.document import Figure, Paragraph, Section, Table
from labreduce.core.errors import InputError
from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.kinds.jet.reduction import reduce_workbook
from labreduce.kinds.jet.validation import (d_av_um, d_saut_um, history_from_jet_workbook, max_abs_dq3,
                                            relative_error_percent)
from labreduce.kinds.jet.validation import is_synthetic_psd as is_synthetic  # one reading of the mark
from labreduce.pbm import cases, parse, run_config
from labreduce.pbm.model import rebin_fractions
from labreduce.readers.psd import bed_psd_classes
from labreduce.studies.engine import run_tasks
from labreduce.studies.predict import PERCENTILES, band

#: printed initial-bed Sauter diameters: the PBM input (Table 6-2) and the measurement before attrition (Table 6-3)
D_SAUT_TABLE_6_2_UM = 126.1
D_SAUT_MEASURED_BEFORE_UM = 109.4
SYNTHETIC_NOTE = ("SYNTHETIC final PSD (model output plus noise): a check of the pipeline, not a validation; "
                  "the errors below say nothing about the model")


def validation_config(history, initial_psd=None) -> dict:
    """The ``validation`` case (Table 6-2 set-up) with the operating history and set-up of the jet workbook
    ``history`` and the initial PSD of ``initial_psd`` (default: the case's reconstructed EXP 1 bed)."""
    raw = cases.validation_case()
    segs, setup = history_from_jet_workbook(history)
    raw["simulation"].update({"t_days": setup["t_days"], "psd_times_days": []})
    if initial_psd is not None:
        e, x = bed_psd_classes(initial_psd)
        raw["simulation"].update({"edges_um": [float(v) for v in e], "n_classes": len(e) - 1})
        raw["initial_psd"] = {"mass_kg": setup["m_bed0_kg"], "kind": "table", "edges_um": [float(v) for v in e],
                              "fractions": [float(v) for v in x]}
    else:
        raw["initial_psd"]["mass_kg"] = setup["m_bed0_kg"]
    raw["material"].update({"rho_p": setup["rho_p"], "name": setup["material"]})
    raw["gas"] = {"name": setup["gas"], "T_K": setup["T_K"], "P_Pa": setup["P_Pa"]}
    raw["units"][0].update({"d_bed": setup["d_bed_m"], "h_tot": setup["h_tot_m"], "n_or": setup["n_or"]})
    raw["schedule"] = segs
    return raw


def interval_rates(t_s, lost_cum_kg, t_start, t_end, m_bed0: float) -> np.ndarray:
    """Loss rate per interval [1/s] from a cumulative loss curve: Δm / ((m_bed,0 − m_lost(t_end)) Δt)."""
    t = np.concatenate([[0.0], np.asarray(t_s, float)])
    c = np.concatenate([[0.0], np.asarray(lost_cum_kg, float)])
    a, b = np.interp(t_start, t, c), np.interp(t_end, t, c)
    dt = np.asarray(t_end, float) - np.asarray(t_start, float)
    return (b - a) / ((m_bed0 - b) * dt)


def run_validation_sample(payload: dict) -> dict:
    """One validation run (on a Dask worker): final bed d_av, d_Saut, fractions and the interval loss rates."""
    cfg = parse(payload["raw"])
    res = run_config(cfg, payload["kernels"], scheme=payload["scheme"], dt=payload["dt_s"],
                     kernel_source=payload["source"])
    e = res.model.edges * 1e6
    x = res.bed_m / res.bed_m.sum()
    ts = res.time_series()
    rates = interval_rates(ts["t_s"], ts["mass_lost_cum_kg"], payload["t_start"], payload["t_end"],
                           cfg.initial_psd["mass_kg"])
    return {"index": payload["index"], "d_av_um": d_av_um(e, x), "d_saut_um": d_saut_um(e, x),
            "x_final": x.tolist(), "rates": rates.tolist(), "mass_lost_kg": float(res.mass_lost),
            "run": {k: v for k, v in res.to_json().items() if k != "wall_s"}}


@dataclass
class ValidationStudy:
    """Predicted against measured EXP 1: loss-rate history, final bed sizes with bands, Eq 6-77 errors."""

    weighings: pd.DataFrame  # the jet kind's intervals with the predicted rates
    edges_um: np.ndarray
    x_initial: np.ndarray
    central: dict  # outcome of the central-kernel run
    samples: list  # outcomes of the kernel draws
    kernels: dict
    seed: int
    files: dict
    x_final_measured: np.ndarray | None = None
    synthetic_final: bool = False
    failures: list = field(default_factory=list)
    history_segments: int = 0
    kind: str = "pbm_validation"

    # ------------------------------------------------------------------ numbers
    def size_bands(self) -> dict:
        return {k: {"central": self.central[k], **band([s[k] for s in self.samples] or [self.central[k]]),
                    "unit": "um"} for k in ("d_av_um", "d_saut_um")}

    def segment_table(self) -> pd.DataFrame:
        """Per condition segment: time-weighted measured and predicted rate Σ Δm / Σ (m_bed Δt)."""
        w = self.weighings[self.weighings["measured"]]
        rows = []
        for s, g in w.groupby("segment", sort=True):
            mdt = (g["bed_mass_kg"] * g["dt_s"]).sum()
            meas = g["dm_kg"].sum() / mdt
            pred = (g["rate_pred_per_s"] * g["bed_mass_kg"] * g["dt_s"]).sum() / mdt
            rows.append({"segment": int(s), "phase": g["phase"].iloc[0], "u_jet_m_s": g["u_jet_m_s"].iloc[0],
                         "d_or_mm": g["d_or_m"].iloc[0] * 1e3, "t_start_days": g["t_start_s"].min() / 86400,
                         "t_end_days": g["t_end_s"].max() / 86400, "rate_measured_per_s": meas,
                         "rate_predicted_per_s": pred, "ratio_predicted_measured": pred / meas if meas else math.nan})
        return pd.DataFrame(rows)

    def loss_rate_stats(self) -> dict:
        """Whole-history agreement: RMS of ln(predicted/measured) over the measured intervals with a positive rate,
        and the total loss measured and predicted."""
        w = self.weighings[self.weighings["measured"] & (self.weighings["rate_per_s"] > 0)]
        lr = np.log(w["rate_pred_per_s"] / w["rate_per_s"])
        lr = lr[np.isfinite(lr)]
        return {"intervals": int(len(lr)), "rms_log_ratio": float(np.sqrt(np.mean(lr ** 2))) if len(lr) else math.nan,
                "median_ratio": float(np.exp(np.median(lr))) if len(lr) else math.nan,
                "loss_measured_kg": float(self.weighings["dm_kg"].sum()),
                "loss_predicted_kg": float(self.central["mass_lost_kg"])}

    def errors(self) -> dict | None:
        """Eq 6-77 against the measured final PSD (None without one); bands over the kernel draws."""
        if self.x_final_measured is None:
            return None
        e, m = self.edges_um, self.x_final_measured
        dav, ds = d_av_um(e, m), d_saut_um(e, m)
        out = {"status": "synthetic" if self.synthetic_final else "measured",
               "d_av_exp_um": dav, "d_saut_exp_um": ds,
               "e_d_av_percent": relative_error_percent(dav, self.central["d_av_um"]),
               "e_d_saut_percent": relative_error_percent(ds, self.central["d_saut_um"]),
               "max_abs_dQ3_percent": max_abs_dq3(m, self.central["x_final"])}
        if self.samples:
            out["e_d_av_percent_band"] = band([relative_error_percent(dav, s["d_av_um"]) for s in self.samples])
            out["e_d_saut_percent_band"] = band([relative_error_percent(ds, s["d_saut_um"]) for s in self.samples])
        if self.synthetic_final:
            out["note"] = SYNTHETIC_NOTE
        return out

    def initial_state(self) -> dict:
        e, x = self.edges_um, self.x_initial
        ds = d_saut_um(e, x)
        return {"d_av_um": d_av_um(e, x), "d_saut_um": ds, "d_saut_table_6_2_um": D_SAUT_TABLE_6_2_UM,
                "d_saut_measured_before_um": D_SAUT_MEASURED_BEFORE_UM,
                "e_initial_vs_measured_before_percent": relative_error_percent(D_SAUT_MEASURED_BEFORE_UM, ds)}

    # ------------------------------------------------------------------ outputs
    def to_json(self) -> dict:
        err = self.errors()
        doc = {"loss_rate": self.loss_rate_stats(), "segments": self.segment_table().to_dict(orient="records"),
               "final_bed": self.size_bands(), "initial_bed": self.initial_state(), "percentiles": list(PERCENTILES),
               "samples": len(self.samples), "seed": self.seed, "kernels": self.kernels, "failed": self.failures,
               "final_psd": None if err is None else err["status"], "run": self.central["run"],
               "history_segments": self.history_segments, "files": self.files}
        if err is not None:
            doc["synthetic_check" if self.synthetic_final else "validation"] = err
        return doc

    def report(self) -> str:
        s, ls, ini = self.size_bands(), self.loss_rate_stats(), self.initial_state()
        lines = [f"PBM against EXP 1 ({ls['intervals']} weighing intervals, {len(self.samples)} kernel draws, seed "
                 f"{self.seed})",
                 f"  loss-rate history (Fig 6-11): median predicted/measured {ls['median_ratio']:.3g}, RMS of "
                 f"ln ratio {ls['rms_log_ratio']:.3g}; loss measured {ls['loss_measured_kg'] * 1e3:.4g} g, "
                 f"predicted {ls['loss_predicted_kg'] * 1e3:.4g} g",
                 f"  initial bed d_Saut {ini['d_saut_um']:.2f} um (Table 6-2 {D_SAUT_TABLE_6_2_UM} um; measured "
                 f"before attrition {D_SAUT_MEASURED_BEFORE_UM} um, "
                 f"e = {ini['e_initial_vs_measured_before_percent']:.1f} %)"]
        for k, lab in (("d_av_um", "d_av"), ("d_saut_um", "d_Saut")):
            b = s[k]
            lines.append(f"  predicted final {lab:<7} {b['central']:.2f} um (median {b['median']:.2f}, 5-95 % "
                         f"{b['p05']:.2f} .. {b['p95']:.2f} um)")
        err = self.errors()
        if err is not None:
            head = "  SYNTHETIC final PSD - pipeline check, NOT a validation:" if self.synthetic_final else \
                "  against the measured final PSD (Eq 6-77):"
            lines += [head, f"    d_av exp {err['d_av_exp_um']:.2f} um, e = {err['e_d_av_percent']:.2f} %; d_Saut exp "
                            f"{err['d_saut_exp_um']:.2f} um, e = {err['e_d_saut_percent']:.2f} %; max |dQ3| "
                            f"{err['max_abs_dQ3_percent']:.2f} points"]
        fixed = self.kernels.get("fixed", [])
        if fixed:
            lines.append("  kernels fixed (no covariance): " + ", ".join(f["kernel"] for f in fixed))
        for f in self.failures:
            lines.append(f"  sample {f['index']} FAILED twice: {f['errors'][-1]}")
        return "\n".join(lines)

    def figure(self):
        """Fig 6-11-like loss-rate history (measured, predicted, band) and the cumulative bed PSDs."""
        import matplotlib  # heavy: loaded only when figures are drawn

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        w = self.weighings
        t = 0.5 * (w["t_start_s"] + w["t_end_s"]) / 86400
        fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
        if self.samples:
            r = np.asarray([s["rates"] for s in self.samples], float)
            lo, hi = np.nanpercentile(r, [PERCENTILES[0], PERCENTILES[2]], axis=0)
            ax[0].fill_between(t, lo, hi, alpha=0.3, step="mid", label="PBM 5-95 %")
        ax[0].plot(t, w["rate_pred_per_s"], drawstyle="steps-mid", label="PBM")
        ax[0].plot(t[w["measured"]], w["rate_per_s"][w["measured"]], "k.", ms=3, label="EXP 1 weighings (jet kind)")
        ax[0].set_yscale("log")
        ax[0].set_xlabel("time [days]")
        ax[0].set_ylabel("loss rate R [1/s]")
        ax[0].legend(fontsize=8)
        mid = self.edges_um[1:]
        ax[1].plot(mid, np.cumsum(self.x_initial) * 100, label="initial")
        ax[1].plot(mid, np.cumsum(self.central["x_final"]) * 100, label="PBM final")
        if self.samples:
            q = np.cumsum(np.asarray([s["x_final"] for s in self.samples], float), axis=1) * 100
            lo, hi = np.percentile(q, [PERCENTILES[0], PERCENTILES[2]], axis=0)
            ax[1].fill_between(mid, lo, hi, alpha=0.3, label="PBM final 5-95 %")
        if self.x_final_measured is not None:
            ax[1].plot(mid, np.cumsum(self.x_final_measured) * 100, "k--",
                       label="SYNTHETIC 'measured' final (model + noise)" if self.synthetic_final else "measured final")
        ax[1].set_xscale("log")
        ax[1].set_xlabel("particle size [um]")
        ax[1].set_ylabel("Q3 [%]")
        ax[1].legend(fontsize=8)
        for a in ax:
            a.grid(alpha=0.3)
        fig.suptitle("PBM against EXP 1" + (" - SYNTHETIC final PSD: pipeline check, not a validation"
                                            if self.synthetic_final else ""))
        fig.tight_layout()
        return fig

    def report_sections(self) -> list:
        text = ("Loss-rate history and final bed sizes predicted over the EXP 1 history, against the weighings "
                "reduced by the jet kind (thesis Fig 6-11) and, where given, the final bed PSD (Eq 6-77).")
        if self.synthetic_final:
            text += " " + SYNTHETIC_NOTE + "."
        sb = pd.DataFrame([{"size": k, **v} for k, v in self.size_bands().items()])
        return [Section("PBM against EXP 1", [Paragraph(text), Table("Loss rate per condition segment",
                                                                     self.segment_table()),
                                              Table("Predicted final bed sizes", sb),
                                              Figure("Loss-rate history and bed PSDs", self.figure())])]

    def write(self, out) -> list[Path]:
        """``validation.json``, ``validation_loss_rate.csv``, ``validation_segments.csv``, ``validation_psd.csv``,
        ``validation.png`` (and ``validation_psd.png``, the same figure, under the former name)."""
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        e = self.edges_um
        psd = {"size_lo_um": e[:-1], "size_hi_um": e[1:], "initial": self.x_initial,
               "final_pbm": self.central["x_final"]}
        if self.x_final_measured is not None:
            psd["final_synthetic" if self.synthetic_final else "final_measured"] = self.x_final_measured
        fig = self.figure()
        paths = [write_json(out / "validation.json", self.to_json()),
                 write_csv(out / "validation_loss_rate.csv", self.weighings),
                 write_csv(out / "validation_segments.csv", self.segment_table()),
                 write_csv(out / "validation_psd.csv", pd.DataFrame(psd)),
                 save_figure(fig, out / "validation.png")]
        plt.close(fig)
        tmp = out / "validation_psd.png.tmp"  # the same figure under the former name, copied rather than redrawn
        shutil.copyfile(paths[-1], tmp)
        tmp.replace(out / "validation_psd.png")
        paths.append(out / "validation_psd.png")
        return paths


def validate_exp1(history, dist, *, initial_psd=None, final_psd=None, samples: int = 0, seed: int = 0,
                  scheme: str = "fast", dt: float = 60.0, synthetic: bool | None = None, workers=None,
                  scheduler=None, processes: bool = True, progress=None, client=None) -> ValidationStudy:
    """Run the EXP 1 validation: the central kernels and ``samples`` draws of ``dist`` over the history of the jet
    workbook ``history``; compare with its weighings and (``final_psd``) the final bed PSD. ``synthetic``: force
    the label of the final PSD (default: read from its header)."""
    if samples < 0:
        raise InputError("the number of samples must not be negative", field="--samples", got=samples)
    raw = validation_config(history, initial_psd)
    cfg = parse(raw)
    iv = reduce_workbook(Path(history), sensitivity=False).intervals  # the intervals only: no sensitivity table
    cols = ["t_start_s", "t_end_s", "dt_s", "dm_kg", "cum_loss_kg", "bed_mass_kg", "rate_per_s", "measured",
            "phase", "u_jet_m_s", "d_or_m", "segment"]
    w = iv[cols].copy()
    base = {"raw": raw, "scheme": scheme, "dt_s": dt, "t_start": w["t_start_s"].to_numpy(),
            "t_end": w["t_end_s"].to_numpy(), "source": dist.source}
    payloads = [{**base, "kernels": dist.central, "index": -1}]
    if dist.varied:
        payloads += [{**base, "kernels": dist.draw(i, seed), "index": i} for i in range(samples)]
    er = run_tasks(run_validation_sample, payloads, workers=workers, scheduler=scheduler, processes=processes,
                   progress=progress, desc="validate EXP 1", client=client)
    central = er.results[0]
    if central is None:
        raise InputError(f"the central validation run failed twice: {er.failures[0]['errors'][-1]}")
    w["rate_pred_per_s"] = central["rates"]
    edges = np.asarray(cfg.simulation["edges_um"], float)
    x0 = np.asarray(raw["initial_psd"]["fractions"], float) if raw["initial_psd"]["kind"] == "table" else \
        bed_psd_classes(raw["initial_psd"]["path"])[1]
    xm, synth = None, False
    if final_psd is not None:
        ef, xf = bed_psd_classes(final_psd)
        xm = xf if len(ef) == len(edges) and np.allclose(ef, edges, rtol=1e-6) else rebin_fractions(ef, xf, edges)
        synth = is_synthetic(final_psd) if synthetic is None else bool(synthetic)
    files = {"history": str(history), "initial_psd": str(initial_psd or raw["initial_psd"].get("path", "table")),
             "final_psd": None if final_psd is None else str(final_psd)}
    return ValidationStudy(w, edges, x0 / x0.sum(), central, [r for r in er.results[1:] if r is not None],
                           dist.describe(), seed, files, xm, synth, list(er.failures), len(raw["schedule"]))
