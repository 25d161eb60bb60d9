"""Result of a PBM run: mass balance, attrition by source, make-ups, time series, bed PSDs, figures, report."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.pbm import ledger
from labreduce.pbm.config import MODEL_CHOICES
from labreduce.reports import Equation, Figure, Paragraph, Section, Table, render_result_report


def _d32(m, d):
    m = np.asarray(m, float)
    s = (m / d).sum()
    return float(m.sum() / s) if s > 0 else float("nan")


def _d43(m, d):
    m = np.asarray(m, float)
    return float((m * d).sum() / m.sum()) if m.sum() > 0 else float("nan")


@dataclass
class PBMResult:
    """Outcome of :func:`labreduce.pbm.model.run`.

    Mass balance (reported every run): initial + make-up = inventory of every unit + lost, to 1e-9 relative.
    """

    model: object
    scheme: str
    dt: float
    steps: int
    wall_s: float
    t_end_s: float
    series: np.ndarray
    segments: list
    psds: dict
    bed_m: np.ndarray
    bed_n: np.ndarray
    holdups: dict
    mass_initial: float
    mass_makeup: float
    mass_lost: float
    attrition: dict
    makeups: list
    n_makeups: int
    flags: list = field(default_factory=list)
    guard_counts: dict = field(default_factory=dict)
    ne: int = 0
    discretisation: dict | None = None  # the estimated discretisation error (labreduce.pbm.numerics)

    # ------------------------------------------------------------------ derived numbers
    @property
    def mass_final(self) -> float:
        return float(sum(self.holdups.values()))

    @property
    def mass_balance_rel_error(self) -> float:
        """|initial + make-up − (inventory + lost)| / (initial + make-up)."""
        inn = self.mass_initial + self.mass_makeup
        return abs(inn - self.mass_final - self.mass_lost) / inn

    @property
    def bed_sizes(self) -> np.ndarray:
        """Tracked class sizes [m] (class midpoint where a class is empty)."""
        mid = self.model.mid
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.where((self.bed_m > 0) & (self.bed_n > 0), np.cbrt(self.bed_m / np.where(self.bed_n > 0,
                                                                                            self.bed_n, 1)), mid)
        return d

    @property
    def bed_d32_um(self) -> float:
        return _d32(self.bed_m, self.bed_sizes) * 1e6

    @property
    def bed_d43_um(self) -> float:
        return _d43(self.bed_m, self.bed_sizes) * 1e6

    @property
    def loss_d32_um(self) -> float:
        """Sauter diameter of the loss stream over the run (mass-weighted over saved intervals)."""
        ts = self.time_series()
        if ts.empty:
            return float("nan")
        w = ts["loss_rate_kg_s"].to_numpy()
        d = ts["loss_d32_um"].to_numpy()
        ok = np.isfinite(d) & (w > 0)
        if not ok.any():
            return float("nan")
        return float(w[ok].sum() / (w[ok] / d[ok]).sum())

    @property
    def dt_max_s(self) -> float:
        return float(min(s.dt_max for s in self.segments))

    def time_series(self) -> pd.DataFrame:
        """Saved rows: inventories per unit, loss/elutriation/circulation/attrition rates (interval means),
        cyclone efficiency, make-up mass, bed/elutriate/loss Sauter and bed d43."""
        df = pd.DataFrame(self.series, columns=ledger.SERIES_COLUMNS)
        df.insert(1, "t_days", df["t_s"] / 86400.0)
        return df

    def bed_psds(self) -> pd.DataFrame:
        """Bed PSDs at the saved times: one column per time (mass fraction per class), class edges in µm."""
        e = self.model.edges * 1e6
        out = pd.DataFrame({"size_lo_um": e[:-1], "size_hi_um": e[1:]})
        for t in sorted(self.psds):
            m = self.psds[t]
            out[f"t_{t:.4g}_days"] = m / m.sum()
        return out

    # ------------------------------------------------------------------ summaries
    def to_json(self) -> dict:
        """The ``--json`` summary (final values)."""
        # d_min of the first segment with a jet (a porous-base-only start has no jet d_min)
        s0 = next((s for s in self.segments if s.seg.u_jet > 0), self.segments[0])
        return {
            "case": self.model.cfg.name,
            "scheme": self.scheme,
            "dt_s": self.dt,
            "steps": self.steps,
            "wall_s": self.wall_s,
            "t_days": self.t_end_s / 86400.0,
            "n_classes": self.model.N,
            "dt_max_s": self.dt_max_s,
            "d_min_jet_um": s0.d_min_jet * 1e6,
            "d_min_cyc_um": (s0.d_min_cyc[0] * 1e6) if s0.d_min_cyc else None,
            "mass_initial_kg": self.mass_initial,
            "mass_makeup_kg": self.mass_makeup,
            "mass_lost_kg": self.mass_lost,
            "mass_final_kg": self.mass_final,
            "mass_balance_rel_error": self.mass_balance_rel_error,
            "attrition_kg": dict(self.attrition),
            "makeups": [{"t_days": t / 86400.0, "mass_kg": m} for t, m in self.makeups],
            "bed_d32_um": self.bed_d32_um,
            "bed_d43_um": self.bed_d43_um,
            "loss_d32_um": self.loss_d32_um,
            "numerics": self.model.cfg.simulation.get("numerics") or "thesis",
            "grid": "explicit edges" if self.model.cfg.simulation.get("edges_um") is not None else
            self.model.cfg.simulation.get("grid", "uniform"),
            "discretisation_error": self.discretisation,
        }

    def details(self) -> dict:
        """Everything else worth keeping: per-segment pre-processing, hold-ups, guards, flags."""
        segs = []
        for s in self.segments:
            segs.append({"t_start_days": s.seg.t_start_s / 86400, "t_end_days": s.seg.t_end_s / 86400,
                         "u_jet_m_s": s.seg.u_jet, "d_or_m": s.seg.d_or, "q_pb_m3_s": s.seg.q_pb,
                         "u_sup_m_s": s.u_sup, "u_mf_m_s": s.u_mf, "eps_mf": s.eps_mf, "h_bed_m": s.h_bed,
                         "h_jet_m": s.h_jet, "X_jet": s.X_jet, "R_jet_1_s": s.R_jet, "u_jet0_m_s": s.u_jet0,
                         "d_min_jet_um": s.d_min_jet * 1e6, "d_min_cyc_um": [d * 1e6 for d in s.d_min_cyc],
                         "u_cyc_in_m_s": s.u_cyc_in, "tau_freeboard_s": s.tau_freeboard, "tau_cyc_s": s.tau_cyc,
                         "tau_rec_s": s.tau_rec, "dt_max_s": s.dt_max, "d_max_elut_um": s.d_max_elut * 1e6,
                         "cyclone_cut_size_um": [m["d_star_v"] * 1e6 for m in s.mus]})
        return {"configuration": self.model.cfg.configuration, "kernels": self.model.kernel_source,
                "holdups_kg": self.holdups, "guards": self.guard_counts, "segments": segs,
                "flags": [f.to_dict() for f in self.flags]}

    def report(self) -> str:
        j = self.to_json()
        lines = [f"PBM {j['case']} ({self.model.cfg.configuration}), scheme {self.scheme}, dt {self.dt:g} s, "
                 f"{self.steps} steps, {j['t_days']:.4g} days, {self.model.N} classes, wall {self.wall_s:.2f} s "
                 f"({self.steps / max(self.wall_s, 1e-9):.0f} steps/s)",
                 f"  dt_max (Eq 6-26) {j['dt_max_s']:.4g} s; d_min jet {j['d_min_jet_um']:.2f} um"
                 + (f", cyclone {j['d_min_cyc_um']:.2f} um" if j['d_min_cyc_um'] is not None else ""),
                 f"  mass: initial {j['mass_initial_kg']:.6g} kg + make-up {j['mass_makeup_kg']:.6g} kg = "
                 f"inventory {j['mass_final_kg']:.6g} kg + lost {j['mass_lost_kg']:.6g} kg "
                 f"(relative error {j['mass_balance_rel_error']:.2e})",
                 "  inventory: " + ", ".join(f"{k} {v:.6g} kg" for k, v in self.holdups.items()),
                 "  attrition: " + ", ".join(f"{k} {v:.6g} kg" for k, v in j["attrition_kg"].items()),
                 f"  make-ups: {self.n_makeups}" + (f" (first at {j['makeups'][0]['t_days']:.3f} d)"
                                                     if j["makeups"] else ""),
                 f"  bed d32 {j['bed_d32_um']:.2f} um, d43 {j['bed_d43_um']:.2f} um; loss d32 "
                 f"{j['loss_d32_um']:.2f} um"]
        if self.discretisation:
            lines.append("  discretisation error (estimated): " + self._error_text())
        for f in self.flags:
            lines.append(f"  {f}")
        return "\n".join(lines)

    def _error_text(self) -> str:
        d = self.discretisation
        parts = []
        for k, name in (("bed_d32_um", "bed d32"), ("bed_d43_um", "d43"), ("mass_lost_kg", "mass lost"),
                        ("makeup_times", "make-up times")):
            v = d["relative_error"][k]
            parts.append(f"{name} {'different make-up count' if v is None else f'{100 * v:.2g} %'}")
        return ", ".join(parts) + f" ({d['n_classes']} against {d['n_classes_companion']} classes)"

    def choices_table(self) -> pd.DataFrame:
        """The [model] options of this run: value, default and the source of the choice."""
        cfg = self.model.cfg
        return pd.DataFrame([{"option": f"model.{k}", "value": str(cfg.model[k]), "default": str(allowed[0]),
                              "source": src} for k, (allowed, src) in MODEL_CHOICES.items()])

    def error_table(self) -> pd.DataFrame:
        """The discretisation-error estimate as a table (empty when none was made)."""
        if not self.discretisation:
            return pd.DataFrame(columns=["metric", "estimated relative error [%]"])
        rows = [{"metric": k, "estimated relative error [%]": (float("inf") if v is None else 100 * v)}
                for k, v in self.discretisation["relative_error"].items()]
        return pd.DataFrame(rows)

    # ------------------------------------------------------------------ report document (labreduce.reports)
    kind = "pbm"

    @property
    def files(self) -> list:
        cfg = self.model.cfg
        out = [Path(cfg.source)] if cfg.source else []
        if cfg.initial_psd.get("kind") == "file" and cfg.initial_psd.get("path"):
            out.append(Path(cfg.initial_psd["path"]))
        return [p for p in out if p.is_file()]

    @property
    def settings(self) -> dict:
        sim = self.model.cfg.simulation
        return {"case": self.model.cfg.name, "configuration": self.model.cfg.configuration, "scheme": self.scheme,
                "dt_s": self.dt, "t_days": self.t_end_s / 86400.0, "n_classes": self.model.N,
                "save_dt_s": sim["save_dt_s"], "hydrodynamics": sim["hydrodynamics"],
                "subtract_intercepts": sim["subtract_intercepts"], "kernels": self.model.kernel_source,
                "breakability": self.model.cfg.material["breakability"],
                "makeup_tolerance": self.model.cfg.makeup["tolerance"]}

    def report_sections(self) -> list:
        j = self.to_json()
        methods = Section("Methods", [
            Paragraph("0-D mass-based population balance on fixed size classes with a tracked mother size per class "
                      "(thesis Ch. 6), solved module by module in the order of the solids flow: jet region and "
                      "bubbling bed, freeboard entrainment (Choi et al. 1999), cyclones (attrition, then "
                      "Muschelknautz separation), recycle legs, make-up. Modelling choices where the thesis is "
                      "silent are listed in docs/decisions.md."),
            Equation("m_i(t+dt) = m_i(t) (1 - R_i dt);  d_i(t+dt) = d_i(t) (1 - R_i dt)^(1/3)", "6-8, 6-16"),
            Equation("d_min = b_sp / (alpha H/Kc^2 rho_p v_crit^2)", "6-23"),
            Equation("dt_max = min(tau_freeboard, tau_cyc, tau_rec)", "6-26"),
            Equation("R'_jet,i = (R_jet / X_jet) d_i / d_av", "6-47, 6-52"),
            Equation("R'_bb,i = (R_bb / X_bb) d_Saut / d_i", "6-56, 6-59")])
        bal = pd.DataFrame([
            {"quantity": "initial inventory [kg]", "value": j["mass_initial_kg"]},
            {"quantity": "make-up [kg]", "value": j["mass_makeup_kg"]},
            {"quantity": "lost [kg]", "value": j["mass_lost_kg"]},
            {"quantity": "final inventory [kg]", "value": j["mass_final_kg"]},
            {"quantity": "mass balance relative error [-]", "value": j["mass_balance_rel_error"]},
            {"quantity": "jet attrition [kg]", "value": j["attrition_kg"]["jet"]},
            {"quantity": "bubbling-bed attrition [kg]", "value": j["attrition_kg"]["bubbling_bed"]},
            {"quantity": "cyclone attrition [kg]", "value": j["attrition_kg"]["cyclone"]},
            {"quantity": "make-ups [-]", "value": float(self.n_makeups)},
            {"quantity": "bed d32 [um]", "value": j["bed_d32_um"]},
            {"quantity": "bed d43 [um]", "value": j["bed_d43_um"]},
            {"quantity": "loss d32 [um]", "value": j["loss_d32_um"]}])
        segs = pd.DataFrame([{k: v for k, v in d.items() if not isinstance(v, list)}
                             for d in self.details()["segments"]])
        figs = self.figures()
        return [methods,
                Section("Mass balance, attrition and sizes", [Table("Final values", bal)]),
                Section("Discretisation error", [
                    Paragraph("Estimated from a companion run on every other class edge (Richardson, p = 1): "
                              + (self._error_text() if self.discretisation else "not estimated for this run") + "."),
                    Table("Estimated relative error per metric", self.error_table())]),
                Section("Open modelling choices", [
                    Paragraph("The choices the thesis leaves open, as run (the [model] table; labreduce pbm "
                              "sensitivity --case CASE runs each alternative and charts its effect)."),
                    Table("Modelling choices", self.choices_table())]),
                Section("Pre-processing per schedule segment", [Table("Segment constants", segs)]),
                Section("Time series", [Figure("Rates, attrition by source, bed sizes and inventory",
                                               figs["time_series"])]),
                Section("Bed PSD", [Figure("Cumulative bed PSD at the saved times", figs["bed_psd"])])]

    # ------------------------------------------------------------------ figures and files
    def figures(self) -> dict:
        import matplotlib  # heavy: loaded only when figures are drawn

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # heavy: loaded only when a figure is drawn

        ts = self.time_series()
        figs = {}
        fig, ax = plt.subplots(2, 2, figsize=(10, 7))
        t = ts["t_days"]
        ax[0, 0].plot(t, ts["loss_rate_kg_s"] * 3.6e6, label="loss")
        ax[0, 0].plot(t, ts["elutriation_rate_kg_s"] * 3.6e6, label="elutriation", alpha=0.7)
        if self.model.cfg.cyclones:
            ax[0, 0].plot(t, ts["circulation_rate_kg_s"] * 3.6e6, label="circulation", alpha=0.7)
        ax[0, 0].set_yscale("log")
        ax[0, 0].set_ylabel("rate [g/h]")
        ax[0, 0].legend()
        for col, lab in (("attrition_jet_kg_s", "jet"), ("attrition_bb_kg_s", "bubbling bed"),
                         ("attrition_cyclone_kg_s", "cyclone")):
            if np.nanmax(ts[col].to_numpy(), initial=0) > 0:
                ax[0, 1].plot(t, ts[col] * 3.6e6, label=lab)
        ax[0, 1].set_ylabel("attrition rate [g/h]")
        ax[0, 1].legend()
        ax[1, 0].plot(t, ts["bed_d32_um"], label="bed d32")
        ax[1, 0].plot(t, ts["bed_d43_um"], label="bed d43")
        ax[1, 0].set_ylabel("size [um]")
        ax[1, 0].set_xlabel("time [days]")
        ax[1, 0].legend()
        ax[1, 1].plot(t, ts["m_bed_kg"], label="bed")
        ax[1, 1].set_ylabel("bed inventory [kg]")
        ax[1, 1].set_xlabel("time [days]")
        for a in ax.flat:
            a.grid(alpha=0.3)
        fig.suptitle(f"PBM {self.model.cfg.name} ({self.scheme})")
        fig.tight_layout()
        figs["time_series"] = fig
        fig2, a2 = plt.subplots(figsize=(6, 4))
        mid = self.model.mid * 1e6
        for tday in sorted(self.psds):
            m = self.psds[tday]
            a2.plot(mid, np.cumsum(m) / m.sum() * 100, label=f"{tday:.3g} d")
        a2.set_xlabel("particle size [um]")
        a2.set_ylabel("Q3 [%]")
        a2.set_xscale("log")
        a2.legend()
        a2.grid(alpha=0.3)
        fig2.tight_layout()
        figs["bed_psd"] = fig2
        return figs

    def write(self, out: str | Path, figures: bool = True, report: bool = False) -> list[Path]:
        """Write ``time_series.csv``, ``bed_psd.csv``, ``summary.json``, figures and (``report``) ``pbm_report.pdf``
        into ``out``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [write_csv(out / "time_series.csv", self.time_series()),
                 write_csv(out / "bed_psd.csv", self.bed_psds()),
                 write_json(out / "summary.json", {**self.to_json(), "details": self.details()})]
        if figures:
            import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

            for name, fig in self.figures().items():
                paths.append(save_figure(fig, out / f"{name}.png"))
                plt.close(fig)
        if report:
            paths.append(render_result_report(self, out / "pbm_report.pdf", name="pbm",
                                              title="Population balance model"))
        return paths
