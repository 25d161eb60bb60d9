"""Figures of a cyclone reduction (matplotlib): R per pass, power laws, the unification line (Fig 4-13), Schumann
plot. Each function takes the result and returns a Figure."""
from __future__ import annotations

import numpy as np

from labreduce.fits.powerlaw import set_point_levels
from labreduce.kinds.sieving import finish_schumann_axes
from labreduce.physics.cyclone import THESIS_EXPONENTS, lumped_group
from labreduce.reports.figstyle import (LEGEND_PT, PAGE_WIDTH_IN, legend_below, readable_log_axis,
                                         series_style)


def _pyplot():
    import matplotlib.pyplot as plt  # heavy optional dependency: loaded only when a figure is drawn

    return plt


def _cond_label(r) -> str:
    return f"{r.feed_lo_um:g}-{r.feed_hi_um:g} µm, μ {r.solids_loading:.2g}"


def figure_R_vs_pass(result):
    """R against pass number, one panel per gas velocity level, with the fitted trend lines."""
    plt = _pyplot()
    c = result.conditions
    lv = set_point_levels(c["gas_velocity_m_s"])
    levels = sorted(set(lv))
    n = len(levels)
    ncol = min(3, n)
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(PAGE_WIDTH_IN, 2.5 * nrow + 0.9), squeeze=False)
    handles, labels = [], []
    i = 0
    for k, L in enumerate(levels):
        ax = axes.flat[k]
        sub = c[lv == L]
        for r in sub.itertuples():
            p = result.passes[result.passes["test_id"] == r.test_id]
            st = series_style(i)
            i += 1
            ok = ~p["excluded"]
            h, = ax.plot(p.loc[ok, "pass_no"], p.loc[ok, "R"], ms=3, color=st["color"], marker=st["marker"],
                         linestyle="none", label=_cond_label(r))
            handles.append(h)
            labels.append(f"{_cond_label(r)} (u {r.gas_velocity_m_s:.3g} m/s)")
            if (~ok).any():
                ax.plot(p.loc[~ok, "pass_no"], p.loc[~ok, "R"], ms=3, mfc="none", color=st["color"],
                        marker=st["marker"], linestyle="none")
            tr = result.trends.get(r.test_id)
            if tr is not None:
                # the trend spans the passes it was fitted to, never the excluded ones
                for sg, ps in p[ok].groupby("segment"):
                    xs = np.array([ps["pass_no"].min(), ps["pass_no"].max()], float)
                    if sg in getattr(tr, "intercepts", {sg: None}):
                        ys = tr.predict(xs, sg) if hasattr(tr, "intercepts") else tr.predict(xs)
                        ax.plot(xs, ys, "-", lw=0.8, color=st["color"])
        ax.set_title(f"u = {sub['gas_velocity_m_s'].mean():.3g} m/s", fontsize=8)
        ax.set_xlabel("pass number [-]")
        ax.set_ylabel("R per pass [-]")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    # one legend under the panels (open markers: excluded passes)
    rows = (len(handles) + 1) // 2
    fig.set_figheight(fig.get_figheight() + 0.14 * rows)
    fig.legend(handles, labels, fontsize=LEGEND_PT, loc="lower center", ncol=2, frameon=False)
    fig.tight_layout(rect=(0, min(0.6, (0.14 * rows + 0.1) / fig.get_figheight()), 1, 1))
    return fig


def figure_power_laws(result):
    """Mean R against u, μ and d_p on log-log axes with the one-variable fits (Table 4-2 method)."""
    plt = _pyplot()
    from matplotlib.ticker import NullFormatter, ScalarFormatter  # with pyplot: only when a figure is drawn

    c = result.conditions[result.conditions["in_fits"]]
    x_of = {"u": c["gas_velocity_m_s"].to_numpy(), "mu": c["solids_loading"].to_numpy(),
            "d": c["d_um"].to_numpy()}
    labels = {"u": "gas inlet velocity u [m/s]", "mu": "solids loading μ [kg/kg]", "d": "particle size d_p [µm]"}
    fig, axes = plt.subplots(1, 3, figsize=(PAGE_WIDTH_IN, 3.6))
    R = c["R_mean"].to_numpy()
    for ax, k in zip(axes, ("u", "mu", "d")):
        others = [o for o in ("u", "mu", "d") if o != k]
        keys = np.column_stack([set_point_levels(x_of[o]) for o in others])
        ov = result.one_variable.get(k)
        groups = {}
        for i, key in enumerate(map(tuple, keys)):
            groups.setdefault(key, []).append(i)
        j = 0
        for key, idx in sorted(groups.items()):
            idx = np.array(idx)
            if len(np.unique(set_point_levels(x_of[k][idx]))) < 3:
                continue
            st = series_style(j)
            col = st["color"]
            j += 1
            names = {"u": "u", "mu": "μ", "d": "d_p"}
            lab = ", ".join(f"{names[o]} {np.mean(x_of[o][idx]):.3g}" for o in others)
            ax.plot(x_of[k][idx], R[idx], st["marker"], ms=4, color=col, label=lab)
            xs = np.linspace(x_of[k][idx].min(), x_of[k][idx].max(), 20)
            # per-level log-log line through that level's points
            b = np.polyfit(np.log(x_of[k][idx]), np.log(R[idx]), 1)
            ax.plot(xs, np.exp(np.polyval(b, np.log(xs))), "-", lw=0.8, color=col)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        readable_log_axis(ax.yaxis)
        ax.set_xlabel(labels[k])
        ax.set_ylabel("mean R per pass [-]")
        title = f"index on {k}: " + (f"{ov.pooled:.2f} ± {ov.pooled_se:.2f}" if ov else "n/a")
        ax.set_title(f"{title}\n(thesis {THESIS_EXPONENTS[k]})", fontsize=LEGEND_PT)
        ax.grid(alpha=0.3, which="both")
        if j:  # under the panel, off the data
            ax.legend(fontsize=LEGEND_PT, loc="upper center", bbox_to_anchor=(0.5, -0.28), frameon=False)
    fig.tight_layout()
    return fig


def figure_unification(result):
    """Mean R against the lumped group X with the fitted line, its 95 % band and the excluded tests (Fig 4-13)."""
    plt = _pyplot()
    u = result.unification
    c = result.conditions
    X = lumped_group(c["gas_velocity_m_s"], c["d_um"] * 1e-6, c["solids_loading"],
                     result.settings["breakability_m2_J"])
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 4.0))
    inf = c["in_fits"].to_numpy()
    ax.errorbar(X[inf], c.loc[inf, "R_mean"], yerr=[c.loc[inf, "R_mean"] - c.loc[inf, "R_minus_mean"],
                                                    c.loc[inf, "R_plus_mean"] - c.loc[inf, "R_mean"]],
                fmt="o", ms=4, capsize=2, lw=0.8, label="mean R over the passes (bars: R⁻ … R⁺)")
    if (~inf).any():
        ax.plot(X[~inf], c.loc[~inf, "R_mean"], "s", color="0.6", ms=4, mfc="none",
                label="excluded (debris at balance resolution)")
    if u is not None:
        xs = np.linspace(0, X.max() * 1.05, 200)
        lo, hi = u.line.predict_band(xs)
        ax.fill_between(xs, lo, hi, color="C1", alpha=0.2, label="95 % band of the line")
        ax.plot(xs, u.line.predict(xs), "C1-", lw=1.2,
                label=(f"R = {u.c_cyc:.3g}·X (through the origin, b_cyc = 0; used)" if u.through_origin
                       else f"R = {u.c_cyc:.3g}·X − {u.b_cyc:.3g}"))
        if u.full is not None:  # the line with intercept the selection did not keep, for comparison
            p = u.selection.p_value if u.selection is not None else float("nan")
            ax.plot(xs, u.full.line.predict(xs), "k--", lw=0.8,
                    label=f"R = {u.full.c_cyc:.3g}·X − {u.full.b_cyc:.3g} (with intercept, not used; p = {p:.2g})")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set_xlabel("X = αH/K_c² u³ / (d_p μ^0.2) [m² kg⁻¹ s⁻¹]")
    ax.set_ylabel("mean extent of attrition per pass R [-]")
    ax.set_title("Cyclone unification line (thesis Fig 4-13, Eq 4-3)")
    ax.grid(alpha=0.3)
    legend_below(ax, ncol=1)
    fig.tight_layout()
    return fig


def figure_schumann(result):
    """Cumulative undersize against d/d_f of cyclone and single-particle debris (thesis Fig 4-10)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 4.0))
    for i, (name, g) in enumerate(result.schumann.groupby("series", sort=False)):
        # zero undersize has no place on a log axis: left out, not clipped to a floor and drawn as data
        g = g[g["cum_undersize_pct"] > 0].sort_values("d_over_df")
        st = series_style(i)
        if len(g):
            st["linestyle"] = "-" if g["source"].iloc[0] == "cyclone" else "--"
            ax.plot(g["d_over_df"], g["cum_undersize_pct"], ms=3.5, label=str(name), **st)
    return finish_schumann_axes(fig, ax, "Schumann plot: cyclone (solid) against single-particle debris (dashed), "
                                "thesis Fig 4-10", LEGEND_PT)


def cyclone_figures(result) -> dict:
    """Every figure of a :class:`~labreduce.kinds.cyclone.result.CycloneResult`, by output name."""
    figs = {"R_vs_pass": figure_R_vs_pass(result)}
    if result.conditions["in_fits"].sum() >= 3:
        figs["mean_R_vs_variables"] = figure_power_laws(result)
    figs["unification"] = figure_unification(result)
    if result.schumann is not None and len(result.schumann):
        figs["schumann"] = figure_schumann(result)
    return figs

