"""Figures of the dem kind (cf. thesis Figures 4-32, 4-35, 4-41, 4-42, 4-47)."""
from __future__ import annotations

import numpy as np
import pandas as pd


def _plt():
    import matplotlib  # heavy optional plotting dependency, loaded only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # heavy: loaded only when a figure is drawn

    return plt


def figure_regional_extent(res):
    """Grouped bars: R_k per region, one bar per simulation, stacked P-W / P-P / wear (log axis)."""
    plt = _plt()
    sims = res.simulations
    names = sims[0].region_names
    fig, ax = plt.subplots(figsize=(6.6, 4.0))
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
        # each bar's number (names listed under the axes); with many bars only in the first region, so that
        # numbers never collide
        for j, tot in enumerate(bottom):
            if tot > 0 and n > 1 and (n <= 4 or j == 0):
                ax.text(x[j] - 0.4 + w * (i + 0.5), tot, str(i + 1), fontsize=7, ha="center", va="bottom")
    ax.set_xticks(x, [f"Region {r}" for r in names], fontsize=8)
    ax.set_ylabel("R_k [-]")
    pos = np.concatenate([s.regional.iloc[:len(names)]["R_k"].to_numpy(float) for s in sims])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    ax.set_yscale("log")
    if len(pos):
        ax.set_ylim(pos.min() / 3, pos.max() * 6)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False)
    if n > 1:
        ax.text(0.0, -0.12, "bars left to right in each region: " + ", ".join(f"{i + 1} {s.name}"
                                                                                for i, s in enumerate(sims)),
                transform=ax.transAxes, fontsize=7, va="top", wrap=True)
    ax.set_title("Regional extent of attrition per pass", fontsize=9)
    fig.tight_layout()
    return fig


def figure_collision_parameters(res):
    """Figure 4-35 style: v² sin θ, N_col/p and η_col per region (chipping regions), P-W and P-P bars."""
    plt = _plt()
    sims = res.simulations
    fig, axes = plt.subplots(1, 3, figsize=(7.0, 2.8))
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
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel(lab, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7)
    fig.suptitle("Collisional parameters in the impact regions", fontsize=9)
    fig.tight_layout()
    return fig


def figure_distributions(res):
    """Impact velocity and angle distributions per impact region (chipping regions) and type, pooled over
    simulations, as fractions of the collisions in the window."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.1))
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
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def figure_power_law(res):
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
        ax.annotate(n, (p, r), fontsize=7)
    ax.set_xlabel("R predicted by A·" + " ".join(f"{k}^{v:.2f}" for k, v in f.exponents.items()) + " [-]",
                  fontsize=8)
    ax.set_ylabel("R (CFD-DEM, Eq 4-44) [-]", fontsize=8)
    fig.tight_layout()
    return fig
