"""Figures of an impact reduction (matplotlib): breakability lines and residuals, angle analysis, fatigue,
Schumann plot. Each function takes the result (or one of its tables) and returns a Figure."""
from __future__ import annotations

import numpy as np
import pandas as pd

from labreduce.kinds.sieving import finish_schumann_axes
from labreduce.reports.figstyle import LEGEND_PT, PAGE_WIDTH_IN, legend_outside, readable_log_axis, series_style


def _pyplot():
    import matplotlib.pyplot as plt  # heavy optional dependency: loaded only when a figure is drawn

    return plt


def _label(f):
    return f"{f.material}, {'washed' if f.washed else 'non-washed'}"


def figure_breakability(result, fit):
    """R against X with the R⁻…R⁺ band, R*, the fitted line and its 95 % band (thesis Figs 3-15, 3-23)."""
    plt = _pyplot()
    runs = result.runs
    g = runs[(runs["material"] == fit.material) & (runs["washed"] == fit.washed) & (runs["impact_no"] == 1)]
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 3.8))
    used = g[g["in_fit"]]
    x = used["X_J_m2"].to_numpy()
    ax.vlines(x, used["R_minus"], used["R_plus"], color="0.7", lw=1.2, label="R⁻ … R⁺")
    ax.plot(x, used["R_star"], "x", color="0.45", ms=4, label="R*")
    for tester, mk in (("SPIT", "o"), ("SIT", "s")):
        s = used[used["tester"] == tester]
        if len(s):
            ax.plot(s["X_J_m2"], s["R"], mk, ms=4, mfc="none", label=f"R ({tester})")
    ex = g[~g["in_fit"]]
    if len(ex):
        ax.plot(ex["X_J_m2"], ex["R"], "r^", ms=5, label="excluded (fragmentation)")
    # the line and its band span the fitted points only: no trend drawn through the excluded data
    xs = np.linspace(0, max(x.max(), 1e-9), 200)
    lo, hi = fit.line.predict_band(xs)
    ax.fill_between(xs, lo, hi, color="C0", alpha=0.2, label="95 % band of the line")
    ax.plot(xs, fit.line.predict(xs), "C0-", lw=1.2,
            label=f"R = {fit.slope:.3g}·X {'−' if fit.b_sp >= 0 else '+'} {abs(fit.b_sp):.3g}")
    ax.set_xlabel("X = ρ_p d_p v_p² sin θ [J m⁻²]")
    ax.set_ylabel(f"extent of breakage {fit.r_definition} [-]")
    ax.set_title(f"Breakability: {_label(fit)}")
    legend_outside(ax)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def figure_residuals(fit):
    """Residuals of a breakability line against X."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 2.8))
    ax.axhline(0, color="0.5", lw=0.8)
    ax.plot(fit.line.x, fit.line.residuals, "o", ms=3.5, mfc="none")
    ax.set_xlabel("X = ρ_p d_p v_p² sin θ [J m⁻²]")
    ax.set_ylabel("residual of R [-]")
    ax.set_title(f"Residuals: {_label(fit)}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def figure_angles(table: pd.DataFrame):
    """The angle analysis of thesis Fig 3-14."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(PAGE_WIDTH_IN, 3.4))
    groups = table.groupby(["material", "washed", "cut_um", "angle_deg"])
    for i, ((mat, washed, cut, ang), g) in enumerate(groups):
        lab = f"{mat} {cut} µm, {ang:g}°"
        st = series_style(i)
        # points joined left to right: sorted by the plotted x
        g1 = g.sort_values("v_sin_m_s")
        a1.plot(g1["v_sin_m_s"], g1["R_sin"], ms=3.5, label=lab, **st)
        if ang < 90:
            g2 = g.sort_values("v_cos_m_s")
            a2.plot(g2["v_cos_m_s"], g2["R_1_minus_sin"], ms=3.5, label=lab, **st)
    a1.set_xlabel("v_p sin θ [m s⁻¹]")
    a1.set_ylabel("R sin θ [-]")
    a2.set_xlabel("v_p cos θ [m s⁻¹]")
    a2.set_ylabel("R (1 − sin θ) [-]")
    a1.set_title("normal component")
    a2.set_title("tangential component")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.legend(*a1.get_legend_handles_labels(), fontsize=LEGEND_PT, loc="lower center", ncol=3, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    rows = (len(groups) + 2) // 3
    fig.set_figheight(3.4 + 0.16 * rows)  # room for the legend under both axes
    fig.tight_layout(rect=(0, min(0.5, 0.16 * rows / fig.get_figheight() + 0.02), 1, 1))
    return fig


def figure_fatigue(table: pd.DataFrame):
    """R per impact against the number of impacts (thesis Figs 3-22, 3-27)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 3.8))
    for i, ((mat, washed, lo, hi, v), g) in enumerate(table.groupby(["material", "washed", "feed_lo_um",
                                                                      "feed_hi_um", "velocity_m_s"])):
        g = g.sort_values("impact_no")
        ax.plot(g["impact_no"], g["R"], ms=3.5, label=f"{mat} {'w' if washed else 'nw'} {lo:g}-{hi:g} µm, {v:g} m/s",
                **series_style(i))
    ax.set_xlabel("number of impacts [-]")
    ax.set_ylabel("extent of breakage R per impact [-]")
    ax.set_yscale("log")
    readable_log_axis(ax.yaxis)
    ax.grid(alpha=0.3, which="both")
    legend_outside(ax)
    fig.tight_layout()
    return fig


def figure_schumann(sch: pd.DataFrame):
    """Schumann plot of the post-test sievings with the fragmentation threshold R′.

    A sieve with zero undersize has no place on a log axis: it is left out (not clipped to a made-up floor and
    drawn as a measurement). R′ (Eq 3-11) is drawn at the cut-off sieve, d/d_f of the cut-off, as a star."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 4.0))
    for i, (rid, g) in enumerate(sch.groupby("run_id")):
        g = g[g["undersize_percent"] > 0].sort_values("d_over_df")
        if len(g):
            ax.plot(g["d_over_df"], g["undersize_percent"], ms=3, label=str(rid), **series_style(i))
    c = sch.drop_duplicates("run_id")
    c = c[c["R_prime"] > 0]
    ax.plot(c["cutoff_over_df"], 100 * c["R_prime"], "k*", ms=9, linestyle="none",
            label="R′ at the cut-off sieve (fragmentation threshold, Eq 3-11)")
    return finish_schumann_axes(fig, ax, "Schumann plot (sieves with zero undersize left out)", LEGEND_PT)


def impact_figures(result) -> dict:
    """Every figure of an :class:`~labreduce.kinds.impact.result.ImpactResult`, by output name."""
    figs = {}
    for f in result.fits:
        key = f"{f.material}_{'washed' if f.washed else 'nonwashed'}"
        figs[f"breakability_{key}"] = figure_breakability(result, f)
        figs[f"residuals_{key}"] = figure_residuals(f)
    if result.angle_table is not None and len(result.angle_table):
        figs["angles"] = figure_angles(result.angle_table)
    if result.fatigue_table is not None and len(result.fatigue_table):
        figs["fatigue"] = figure_fatigue(result.fatigue_table)
    if result.schumann is not None and len(result.schumann):
        figs["schumann"] = figure_schumann(result.schumann)
    return figs
