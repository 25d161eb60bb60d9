"""Experiment kind ``dem``: cyclone attrition from CFD-DEM collision and contact exports (thesis §4.3.7).

``labreduce reduce dem PATH --regions FILE [--json]``. PATH is one simulation folder (``simulation.toml`` and
``collisions*``, ``contacts*``, ``particles*``, ``coupling*`` exports) or a folder of such folders (several
simulations: then the power law across gas velocity, loading and size is fitted, as Table 4-4). The regions file
(TOML) is ``--regions``, else ``PATH/regions.toml``, else the ``region`` column of the exports.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.kinds import ExperimentKind, register
from labreduce.readers import dem as P
from labreduce.kinds.dem import reduction as D
from labreduce.core.result import ReductionResult


@dataclass
class DEMResult(ReductionResult):
    """Regional CFD-DEM attrition of one or several simulations, with the power law across them."""

    simulations: list = field(default_factory=list)  # list[D.DEMSimulation]
    fits: dict = field(default_factory=dict)  # quantity -> PowerLawFit | None
    fit_notes: dict = field(default_factory=dict)
    regions_file: str | None = None

    # -------------------------------------------------------------- numbers
    def overall_table(self) -> pd.DataFrame:
        rows = []
        for s in self.simulations:
            m = s.meta
            rows.append({"simulation": s.name, "u_gas_m_s": m.gas_velocity, "solids_loading": m.solids_loading,
                         "d_p_um": m.particle_diameter * 1e6 if m.particle_diameter else np.nan,
                         "feed_rate_1_s": s.feed_rate, "window_start_s": s.window[0], "window_end_s": s.window[1],
                         "R": s.R, "R_sum": s.R_sum, "R_chip": s.R_chip, "R_wear": s.R_wear,
                         "R_eq_4_3": _experimental_R(s),
                         "share_pw": s.contributions["pw_share"], "share_pp": s.contributions["pp_share"],
                         "share_wear": s.contributions["wear_share"]})
        return pd.DataFrame(rows)

    def fit_table(self) -> pd.DataFrame:
        rows = []
        labels = {"R": "CFD-DEM+[Chipping, Surface Abrasion]", "R_chip": "CFD-DEM+[Chipping]",
                  "R_wear": "CFD-DEM+[Surface Abrasion]"}
        for q, f in self.fits.items():
            row = {"model": labels.get(q, q), "quantity": q}
            if f is None:
                row["note"] = self.fit_notes.get(q, "")
            else:
                for k in ("d_p", "u_gas", "mu"):
                    row[f"exp_{k}"] = f.exponents.get(k, np.nan)
                    row[f"exp_{k}_se"] = f.exponents_se.get(k, np.nan)
                row.update({"prefactor": f.prefactor, "r2": f.r2, "n": f.n, "note": "; ".join(f.notes)})
            rows.append(row)
        return pd.DataFrame(rows)

    def to_json(self) -> dict:
        return {"kind": "dem", "regions_file": self.regions_file,
                "simulations": [s.to_json() for s in self.simulations],
                "power_law": {q: (f.to_dict() if f is not None else {"note": self.fit_notes.get(q)})
                              for q, f in self.fits.items()},
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def tables(self) -> dict[str, pd.DataFrame]:
        t = {"dem_overall": self.overall_table()}
        t["dem_regions"] = pd.concat([s.regional.assign(simulation=s.name) for s in self.simulations],
                                     ignore_index=True)
        t["dem_distributions"] = pd.concat([s.histograms.assign(simulation=s.name) for s in self.simulations],
                                           ignore_index=True)
        if self.fits:
            t["dem_power_law"] = self.fit_table()
        return t

    def summary_rows(self) -> list[dict]:
        return [{"kind": "dem", "experiment": s.name, "R": s.R, "R_chip": s.R_chip, "R_wear": s.R_wear,
                 "u_gas_m_s": s.meta.gas_velocity, "solids_loading": s.meta.solids_loading,
                 "d_p_m": s.meta.particle_diameter} for s in self.simulations]

    def kernels(self) -> list[dict]:
        """A ``cyclone`` kernel from the power law of R across simulations (marked ``source: simulation``).

        R = α_H_Kc2 · c_cyc · u^exp_u · d_p^exp_d · μ^exp_mu with b_cyc = 0: the prefactor A of the fit is
        α_H_Kc2 · c_cyc. Needs all three variables varied across the simulations.
        """
        f = self.fits.get("R")
        if f is None or set(f.exponents) != {"u_gas", "mu", "d_p"}:
            return []
        alpha = float(self.simulations[0].material["breakability"])
        c_cyc = f.prefactor / alpha
        e = f.exponents
        unit_c = f"kg*s^{e['u_gas'] - 2:.6g}*m^{-e['u_gas'] - e['d_p']:.6g}"
        # covariance of (ln A, e_u, e_mu, e_d) -> (c_cyc, exp_u, exp_mu, exp_d): d c / d ln A = c
        order = ["u_gas", "mu", "d_p"]
        idx = [0] + [1 + f.names.index(k) for k in order]
        C = np.asarray(f.covariance, float)[np.ix_(idx, idx)]
        J = np.diag([c_cyc, 1.0, 1.0, 1.0])
        cov = J @ C @ J
        sims = self.simulations
        u = [s.meta.gas_velocity for s in sims]
        d = [s.meta.particle_diameter for s in sims]
        mu = [s.meta.solids_loading for s in sims]
        return [{
            "type": "cyclone", "name": "cyclone_cfd_dem", "material": "F-CLC",
            "equation": "Eq 4-44 (Table 4-4 power law)",
            "parameters": {
                "alpha_H_Kc2": {"value": alpha, "unit": "m^2/J", "source": "Table 3-3 (DEM post-processing input)"},
                "c_cyc": {"value": c_cyc, "unit": unit_c, "stderr": float(np.sqrt(cov[0, 0])), "source": "fit"},
                "b_cyc": {"value": 0.0, "unit": "dimensionless", "source": "none (power law through the origin)"},
                "exp_u": {"value": e["u_gas"], "unit": "dimensionless", "stderr": f.exponents_se["u_gas"],
                          "source": "fit"},
                "exp_d": {"value": e["d_p"], "unit": "dimensionless", "stderr": f.exponents_se["d_p"],
                          "source": "fit"},
                "exp_mu": {"value": e["mu"], "unit": "dimensionless", "stderr": f.exponents_se["mu"],
                           "source": "fit"}},
            "covariance": {"names": ["c_cyc", "exp_u", "exp_mu", "exp_d"], "matrix": cov.tolist()},
            "validity": {"u_cyc_in": {"min": float(min(u)), "max": float(max(u)), "unit": "m/s"},
                         "d_p": {"min": float(min(d)), "max": float(max(d)), "unit": "m"},
                         "mu": {"min": float(min(mu)), "max": float(max(mu)), "unit": "dimensionless"}},
            "source": "simulation",
            "notes": (f"Per-pass extent R = 1 - prod(1 - R_k) (Eq 4-44) of {len(sims)} CFD-DEM simulation(s), "
                      "chipping Eqs 4-45..4-51 and Archard wear Eqs 4-52..4-55 per region, fitted as a joint "
                      f"log-linear power law (R² = {f.r2:.4f}); c_cyc = prefactor / alpha_H_Kc2.")}]

    # -------------------------------------------------------------- figures
    def figures(self) -> dict:
        figs = {"dem_regional_extent": figure_regional_extent(self),
                "dem_collision_parameters": figure_collision_parameters(self),
                "dem_impact_distributions": figure_distributions(self)}
        if self.fits.get("R") is not None:
            figs["dem_power_law"] = figure_power_law(self)
        return figs

    def report_sections(self) -> list:
        from labreduce.reports import Equation, Figure, Paragraph, Section, Table

        figs = self.figures()
        method = Section("CFD-DEM attrition: method", [
            Paragraph("Every collision of the observation window is assigned to a region; the single-particle "
                      "chipping model of washed F-CLC (Chapter 3) applies to collisions above the transition "
                      "velocity, the Archard model to particles sliding on the wall. Regions act in series on a "
                      "particle's pass. Constants: αH/K_c² = {breakability:.3g} m²/J, b_sp = {b_sp:.3g}, "
                      "H = {hardness:.3g} Pa, α_wear = {alpha_wear:.3g} 1/m³.".format(
                          **self.simulations[0].material)),
            Equation("R_chip = αH/K_c² ρ_p d_p ⟨v_p²⟩ sin⟨θ⟩,  v_p > v_p0", "4-45"),
            Equation("v_p0 = √(b_sp / (αH/K_c² ρ_p d_p sin θ))", "4-46"),
            Equation("R_chip,k = R_pw N_col/p,pw η_pw + 2 R_pp N_col/p,pp η_pp", "4-47"),
            Equation("θ = arcsin(v_pⁿ / v_p)", "4-48"),
            Equation("N_col/p = Ṅ_col / Ṅ_p,in,  Ṅ_col = N_col / Δt", "4-49, 4-50"),
            Equation("η_col = N_col(v_p > v_p0) / N_col", "4-51"),
            Equation("R_wear,k = α_wear Fⁿ_k Δs_k y_k / H,  y_k = N_p,w,k / N_p,k,  Δs_k = τ_k v_p,k,  "
                     "τ_k = N_p,k / Ṅ_p,in", "4-52 to 4-55"),
            Equation("R = 1 − Π_k (1 − R_k) ≈ Σ_k R_k", "4-44"),
            Paragraph(f"Averaging: {self.settings.get('averaging', 'region')}; the regional extent counts only the "
                      "mechanisms the regions file assigns to a region. Choices the thesis leaves open are listed "
                      "in docs/decisions.md (CFD-DEM section)."),
        ])
        ov = self.overall_table()
        overall = Section("CFD-DEM attrition: overall extent per pass", [
            Table("Overall extent per simulation (Eq 4-44) and the shares of P-W, P-P collisions and wear",
                  ov[["simulation", "u_gas_m_s", "solids_loading", "d_p_um", "window_start_s", "window_end_s", "R",
                      "R_chip", "R_wear", "share_pw", "share_pp", "share_wear", "R_eq_4_3"]]),
            Paragraph("R_eq_4_3 is the experimental correlation (Eq 4-3 as printed, c_cyc = 1.67×10⁻⁶ kg s/m² of "
                      "Table 6-4) at the simulation's gas velocity, size and loading, for comparison as in the "
                      "thesis's Figure 4-47."),
            Figure("Regional extent of attrition R_k per simulation (cf. thesis Figures 4-41, 4-42)",
                   figs["dem_regional_extent"]),
            Figure("Collisional parameters per region, P-W and P-P (cf. thesis Figures 4-32, 4-35)",
                   figs["dem_collision_parameters"]),
            Figure("Impact velocity and angle distributions in the observation window",
                   figs["dem_impact_distributions"]),
        ])
        sections = [method, overall]
        for s in self.simulations:
            cols = ["region", "mechanisms", "n_col_pw", "n_col_pp", "N_col_p_pw", "N_col_p_pp", "eta_pw", "eta_pp",
                    "v2sin_pw_m2_s2", "v2sin_pp_m2_s2", "R_chip", "y", "F_n_N", "delta_s_m", "R_wear", "R_k"]
            sections.append(Section(f"Simulation {s.name}", [
                Paragraph(f"Window {s.window[0]:g}–{s.window[1]:g} s ({s.window_method}); Ṅ_p,in = "
                          f"{s.feed_rate:.5g} 1/s ({s.feed_rate_source}); R = {s.R:.4g} (Σ R_k = {s.R_sum:.4g})."),
                Table(f"Regional breakdown, {s.name}", s.regional[cols])]))
        if self.fits:
            blocks = [Table("Power dependency on particle size, gas inlet velocity and solids loading (cf. Table 4-4)",
                            self.fit_table())]
            if "dem_power_law" in figs:
                blocks.append(Figure("Overall extent against the fitted power law", figs["dem_power_law"]))
            sections.append(Section("CFD-DEM attrition: power law across simulations", blocks))
        return sections

    def report(self) -> str:
        lines = [f"[[dem reduction]]  {len(self.simulations)} simulation(s), {len(self.files)} file(s)"]
        with pd.option_context("display.width", 180, "display.max_columns", 30):
            lines.append(self.overall_table().to_string(index=False, float_format=lambda v: f"{v:.4g}"))
            for s in self.simulations:
                lines.append(f"[[{s.name}: window {s.window[0]:g}-{s.window[1]:g} s, {s.window_method}]]")
                lines.append(s.regional[["region", "n_col_pw", "n_col_pp", "eta_pw", "eta_pp", "R_chip_pw",
                                         "R_chip_pp", "R_wear", "R_k"]].to_string(
                    index=False, float_format=lambda v: f"{v:.4g}"))
        for q, f in self.fits.items():
            lines.append(f"[[power law of {q} across simulations]]")
            lines.append(f.report() if f is not None else f"    not fitted ({self.fit_notes.get(q)})")
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)


def _experimental_R(s) -> float:
    """The experimental cyclone correlation at the simulation's conditions, for comparison (Fig 4-47): Eq 4-3
    as printed (no intercept) with c_cyc = 1.67e-6 kg s/m² (Table 6-4) and the run's αH/K_c²."""
    from labreduce.physics.cyclone import cyclone_extent

    m = s.meta
    if None in (m.gas_velocity, m.particle_diameter, m.solids_loading) or not m.solids_loading:
        return float("nan")
    return float(cyclone_extent(m.gas_velocity, m.particle_diameter, m.solids_loading,
                                s.material["breakability"], 1.67e-6))


# ------------------------------------------------------------------------------------------------ figures

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_regional_extent(res: DEMResult):
    """Grouped bars: R_k per region, one bar per simulation, stacked P-W / P-P / wear (log axis)."""
    plt = _plt()
    sims = res.simulations
    names = sims[0].region_names
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    n = len(sims)
    w = 0.8 / max(n, 1)
    x = np.arange(len(names))
    colours = {"pw": "#1f77b4", "pp": "#ff7f0e", "wear": "#2ca02c"}
    for i, s in enumerate(sims):
        reg = s.regional.iloc[:len(names)]
        on_c = np.array(["chipping" in m for m in reg["mechanisms"]])
        on_w = np.array(["wear" in m for m in reg["mechanisms"]])
        parts = {"pw": np.where(on_c, reg["R_chip_pw"], 0.0), "pp": np.where(on_c, reg["R_chip_pp"], 0.0),
                 "wear": np.where(on_w, reg["R_wear"], 0.0)}
        bottom = np.zeros(len(names))
        for key, vals in parts.items():
            ax.bar(x - 0.4 + w * (i + 0.5), vals, w * 0.95, bottom=bottom, color=colours[key],
                   edgecolor="black", linewidth=0.3, label={"pw": "P-W chipping", "pp": "P-P chipping",
                                                            "wear": "wear"}[key] if i == 0 else None)
            bottom = bottom + vals
        for j, tot in enumerate(bottom):
            if tot > 0 and n > 1:
                ax.text(x[j] - 0.4 + w * (i + 0.5), tot, s.name, rotation=90, fontsize=5, ha="center", va="bottom")
    ax.set_xticks(x, [f"Region {r}" for r in names], fontsize=8)
    ax.set_ylabel("R_k [-]")
    pos = np.concatenate([s.regional.iloc[:len(names)]["R_k"].to_numpy(float) for s in sims])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    ax.set_yscale("log")
    if len(pos):
        ax.set_ylim(pos.min() / 3, pos.max() * 6)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("Regional extent of attrition per pass", fontsize=9)
    fig.tight_layout()
    return fig


def figure_collision_parameters(res: DEMResult):
    """Figure 4-35 style: v² sin θ, N_col/p and η_col per region (chipping regions), P-W and P-P bars."""
    plt = _plt()
    sims = res.simulations
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.2))
    quantities = [("v2sin", "v_p² sin θ [m²/s²]"), ("N_col_p", "N_col/p [-]"), ("eta", "η_col [-]")]
    names = sims[0].region_names
    chip = [i for i, r in enumerate(names) if "chipping" in sims[0].regional.iloc[i]["mechanisms"]] or \
        list(range(len(names)))
    labels = [f"{s.name}" for s in sims]
    x = np.arange(len(sims))
    w = 0.8 / (2 * len(chip))
    for ax, (q, lab) in zip(axes, quantities):
        j = 0
        for ri in chip:
            for ty, col in (("pw", "#1f77b4"), ("pp", "#ff7f0e")):
                col_name = f"{q}_{ty}_m2_s2" if q == "v2sin" else f"{q}_{ty}"
                vals = [float(np.nan_to_num(s.regional.iloc[ri][col_name])) for s in sims]
                ax.bar(x - 0.4 + w * (j + 0.5), vals, w * 0.95, color=col, alpha=1.0 - 0.5 * (j // 2) / len(chip),
                       edgecolor="black", linewidth=0.3, label=f"R{names[ri]} {ty.upper()}")
                j += 1
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=6)
        ax.set_ylabel(lab, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=6)
    fig.suptitle("Collisional parameters in the impact regions", fontsize=9)
    fig.tight_layout()
    return fig


def figure_distributions(res: DEMResult):
    """Impact velocity and angle distributions per impact region (chipping regions) and type, pooled over
    simulations, as fractions of the collisions in the window."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.2))
    h = pd.concat([s.histograms for s in res.simulations], ignore_index=True)
    reg0 = res.simulations[0].regional
    chip = [r for r, m in zip(reg0["region"], reg0["mechanisms"]) if "chipping" in m] or \
        [r for r in reg0["region"] if r != "(outside)"]
    for ax, q, lab in ((axes[0], "impact_velocity_m_s", "impact velocity v_p [m/s]"),
                       (axes[1], "impact_angle_deg", "impact angle θ [°]")):
        sub = h[(h["quantity"] == q) & h["region"].isin(chip)]
        if sub.empty:
            continue
        width = float((sub["hi"] - sub["lo"]).replace(np.inf, np.nan).min())
        top = float(sub["lo"].max()) + width
        edges = np.arange(0.0, top + width / 2, width)
        for (reg, ty), g in sub.groupby(["region", "type"], sort=True):
            counts = np.zeros(len(edges) - 1)
            idx = np.minimum(np.round(g["lo"].to_numpy() / width).astype(int), len(counts) - 1)
            np.add.at(counts, idx, g["count"].to_numpy())
            ax.stairs(counts / counts.sum(), edges, label=f"region {reg} {ty.upper()}", linewidth=1.0)
        ax.set_xlabel(lab, fontsize=8)
        ax.set_ylabel("fraction of collisions [-]", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    return fig


def figure_power_law(res: DEMResult):
    plt = _plt()
    f = res.fits["R"]
    ov = res.overall_table()
    xs = {"u_gas": ov["u_gas_m_s"].to_numpy(float), "mu": ov["solids_loading"].to_numpy(float),
          "d_p": ov["d_p_um"].to_numpy(float) * 1e-6}
    pred = f.predict(**{k: xs[k] for k in f.exponents})
    fig, ax = plt.subplots(figsize=(4.5, 4.0))
    ax.loglog(pred, ov["R"], "o")
    lo, hi = min(pred.min(), ov["R"].min()) * 0.8, max(pred.max(), ov["R"].max()) * 1.25
    ax.plot([lo, hi], [lo, hi], "k--", linewidth=0.8)
    for p, r, n in zip(pred, ov["R"], ov["simulation"]):
        ax.annotate(n, (p, r), fontsize=5)
    ax.set_xlabel("R predicted by A·" + " ".join(f"{k}^{v:.2f}" for k, v in f.exponents.items()) + " [-]",
                  fontsize=8)
    ax.set_ylabel("R (CFD-DEM, Eq 4-44) [-]", fontsize=8)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------------ reduce

def simulation_folders(path: Path) -> list[Path]:
    """``path`` itself when it holds exports, else its sub-folders that do (sorted)."""
    path = Path(path)
    if not path.is_dir():
        raise InputError("not a folder", file=path, expected="a simulation folder or a folder of simulations")
    if any(P.stream_files(path).values()):
        return [path]
    subs = [p for p in sorted(path.iterdir()) if p.is_dir() and P.stream_files(p)["collisions"]]
    if not subs:
        raise InputError("no simulation found (no collisions export here or in a sub-folder)", file=path,
                         expected="simulation folders with collisions*.csv / *.dump")
    return subs


def reduce(path: Path, regions: str | Path | None = None, **settings) -> DEMResult:
    """Reduce one CFD-DEM simulation folder or a folder of them."""
    path = Path(path)
    st = D.DEMSettings.from_dict(settings)
    folders = simulation_folders(path)
    rfile = Path(regions) if regions else None
    if rfile is None:
        for cand in (path / "regions.toml", path.parent / "regions.toml"):
            if cand.is_file():
                rfile = cand
                break
    rset = P.load_regions(rfile) if rfile else None
    sims = [D.reduce_simulation(f, rset, st) for f in folders]
    if len({tuple(s.region_names) for s in sims}) > 1:
        raise InputError("simulations use different regions", file=path, expected="the same region labels in "
                         "every simulation (or one regions file)")
    res = DEMResult(kind="dem", simulations=sims, regions_file=str(rfile) if rfile else None,
                    settings={k: v for k, v in settings.items()} | {"averaging": st.averaging,
                                                                    "intercept": st.intercept})
    res.files = ([rfile] if rfile else []) + [p for s in sims for p in s.files]
    res.flags = [fl for s in sims for fl in s.flags]
    if len(sims) > 2:
        for q in ("R", "R_chip", "R_wear"):
            res.fits[q], res.fit_notes[q] = D.fit_across(sims, q)
    return res


def _add_arguments(p):
    p.add_argument("--regions", metavar="FILE", help="regions file (TOML); default PATH/regions.toml, else the "
                   "region column of the exports")
    p.add_argument("--window", nargs=2, type=float, metavar=("START", "END"),
                   help="observation window in s (default: simulation.toml [window], else detected steady state)")
    p.add_argument("--averaging", choices=("region", "collision"),
                   help="Eq 4-47 with region means (thesis, default) or summed per collision")
    p.add_argument("--wall-contact", choices=("contacts", "geometry"),
                   help="N_p,w from the particle-wall contacts (default) or, as the thesis, particles within one "
                        "size of the wall (needs wall_radius in the regions file)")
    p.add_argument("--chunk-rows", type=int, metavar="N", help="rows per streamed chunk (default 500000)")


def _settings_from_args(args) -> dict:
    s = {}
    if getattr(args, "regions", None):
        s["regions"] = args.regions
    if getattr(args, "window", None):
        s["window"] = tuple(args.window)
    if getattr(args, "averaging", None):
        s["averaging"] = args.averaging
    if getattr(args, "wall_contact", None):
        s["wall_contact"] = args.wall_contact
    if getattr(args, "chunk_rows", None):
        s["chunksize"] = args.chunk_rows
    return s


register(ExperimentKind(
    name="dem", title="CFD-DEM cyclone attrition (collision and contact exports)", reduce=reduce, schema=None,
    folder="dem", order=25, add_arguments=_add_arguments, settings_from_args=_settings_from_args,
    help="Post-process EDEM / LIGGGHTS collision, contact and particle exports of a cyclone simulation: per region "
         "collision frequency, collisions per particle (Eq 4-49), impact velocity and angle distributions, "
         "collision efficiency (Eq 4-51), chipping (Eqs 4-45..4-47) and Archard wear (Eqs 4-52..4-55) extents, "
         "the overall extent R = 1 - prod(1 - R_k) (Eq 4-44), and the power law across simulations (Table 4-4).",
    extra={"settings": lambda: set(D.DEMSettings.__dataclass_fields__) | {"window_start", "window_end"},
           "path_help": "one simulation folder (simulation.toml with collisions*, contacts*, particles* exports as "
                        "EDEM CSV or LIGGGHTS dumps) or a folder of them"}))
