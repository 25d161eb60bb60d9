"""Figures of the jet kind: loss rate against time (Figure 5-14), the jet power laws, the unification line
(Figure 5-15), the fluidisation curve, and the PBM validation's cumulative bed PSDs. Each takes a result object and
returns a matplotlib Figure.
"""
from __future__ import annotations

import numpy as np
import pandas as pd


def _finish(fig, ax, xlabel: str, ylabel: str, title: str, legend_loc: str):
    """Axis labels, a small title, grid and legend, tight layout: the common finish of the one-panel figures."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc=legend_loc)
    fig.tight_layout()
    return fig


def seg_label(s) -> str:
    """A segment's condition as Figure 5-14 labels it: [u_jet; d_or], or [0; porous]."""
    return "[0; porous]" if s["phase"] == "porous" else f"[{s['u_jet_m_s']:g}; {s['d_or_mm']:g}]"


def _days(r, t):
    return (pd.to_datetime(t) - pd.Timestamp(r.t0)) / pd.Timedelta(days=1)


def figure_rates(r):
    """Ṙ(t) on a log axis, segments labelled [u_jet; d_or] as Figure 5-14, steady windows shaded."""
    import matplotlib.pyplot as plt  # heavy: loaded when a figure is drawn

    fig, ax = plt.subplots(figsize=(7.0, 3.7))
    iv = r.intervals[r.intervals["measured"]]
    tmid = 0.5 * (_days(r, iv["t_start"]) + _days(r, iv["t_end"]))
    for ph, mk, c in (("porous", "o", "C0"), ("jet", "s", "C3")):
        sel = (iv["phase"] == ph).to_numpy()
        ax.plot(tmid[sel], iv["rate_per_s"][sel], mk, ms=3, color=c, mfc="none",
                label="porous base only" if ph == "porous" else "with jet")
    ymax = float(np.nanmax(iv["rate_per_s"])) if len(iv) else 1e-8
    shaded = False
    for s in r.segments.to_dict("records"):
        a, b = _days(r, s["t_start"]), _days(r, s["t_end"])
        ax.axvline(a, color="0.8", lw=0.6)
        if s["steady"]:
            ax.axvspan(_days(r, s["steady_from"]), b, color="C2", alpha=0.15, lw=0,
                       label=None if shaded else "steady window (Eq 5-14)")
            shaded = True
            ax.hlines(s["rate_per_s"], _days(r, s["steady_from"]), b, color="k", lw=1.0)
        ax.text(0.5 * (a + b), ymax * 1.6, seg_label(s) + ("" if s["steady"] else " ✗"), rotation=90,
                fontsize=7, ha="center", va="bottom", color="0.25" if s["steady"] else "C3")
    if np.isfinite(r.R_bb):
        ax.axhline(r.R_bb, color="C0", ls="--", lw=0.8, label=f"Ṙ_bb = {r.R_bb:.3g} s⁻¹")
    ax.set_yscale("log")
    ax.set_ylim(top=ymax * 8)
    ax.set_xlabel("time since the first weighing [days]")
    ax.set_ylabel("normalised loss rate Ṙ [s⁻¹] (Eq 5-12)")
    ax.set_title(f"{r.setup.material}: loss rate, bed-mass basis '{r.settings['bed_mass_basis']}' (✗ = never steady)",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4, frameon=False)
    fig.tight_layout()
    return fig


def figure_power_law(r):
    """Ṙ_jet against u_jet (at the reference orifice) and against d_or (at the reference velocity), with fits."""
    import matplotlib.pyplot as plt  # heavy: loaded when a figure is drawn

    jt = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    u_ref, d_ref = r.fits["u_ref"], r.fits["d_ref"]
    off, ll = r.fits.get("offset_nls"), r.fits.get("loglinear")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 3.3))
    s1 = jt[np.isclose(jt["d_or_m"], d_ref)]
    s2 = jt[np.isclose(jt["u_jet_m_s"], u_ref)]
    a1.errorbar(s1["u_jet_m_s"], s1["R_jet_per_s"], yerr=1.96 * s1["R_jet_se"], fmt="o", ms=4, capsize=2,
                label=f"steady Ṙ_jet, d_or = {d_ref * 1e3:g} mm")
    a2.errorbar(s2["d_or_mm"], s2["R_jet_per_s"], yerr=1.96 * s2["R_jet_se"], fmt="s", ms=4, capsize=2,
                label=f"steady Ṙ_jet, u_jet = {u_ref:g} m/s")
    uu = np.linspace(max(1.0, 0.8 * jt["u_jet_m_s"].min()), 1.05 * jt["u_jet_m_s"].max(), 100)
    dd = np.linspace(0.8 * jt["d_or_m"].min(), 1.05 * jt["d_or_m"].max(), 100)
    if off is not None:
        a1.plot(uu, off.predict(uu, d_ref), "C0-", lw=1, label=f"A u^{off.x:.2f} d^{off.y:.2f} − b (lmfit)")
        a2.plot(dd * 1e3, off.predict(u_ref, dd), "C0-", lw=1, label=f"A u^{off.x:.2f} d^{off.y:.2f} − b (lmfit)")
    kept = r.fits.get("kept")
    if kept is not None and kept is not off:
        a1.plot(uu, kept.predict(uu, d_ref), "C2-.", lw=1.2, label=f"kept: {kept.model}")
        a2.plot(dd * 1e3, kept.predict(u_ref, dd), "C2-.", lw=1.2, label=f"kept: {kept.model}")
    if ll is not None:
        a1.plot(uu, ll.predict(u_jet=uu, d_or=np.full_like(uu, d_ref)), "C1--", lw=1,
                label=f"pure power law, log-linear: x = {ll.exponents['u_jet']:.2f}")
        a2.plot(dd * 1e3, ll.predict(u_jet=np.full_like(dd, u_ref), d_or=dd), "C1--", lw=1,
                label=f"pure power law, log-linear: y = {ll.exponents['d_or']:.2f}")
    a1.set_xlabel("jet velocity u_jet [m s⁻¹]")
    a2.set_xlabel("orifice diameter d_or [mm]")
    for a in (a1, a2):
        a.set_ylabel("Ṙ_jet = Ṙ_tot − Ṙ_bb [s⁻¹] (Eq 5-15)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{r.setup.material}: jet-induced attrition (bars: 95 %)", fontsize=9)
    fig.tight_layout()
    return fig


def figure_unification(r):
    """Ṙ_jet against X = αH/K_c² ρ_p u_jet^x d_or^y with the fitted line, its band and X₀ (Figure 5-15)."""
    import matplotlib.pyplot as plt  # heavy: loaded when a figure is drawn

    u = r.unification
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    jt = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    X = u.line.x
    ax.errorbar(X, u.line.y, yerr=1.96 * jt["R_jet_se"].to_numpy(), fmt="o", ms=4, capsize=2, label="steady Ṙ_jet")
    xs = np.linspace(0, X.max() * 1.05, 200)
    lo, hi = u.line.predict_band(xs)
    ax.fill_between(xs, lo, hi, color="C0", alpha=0.2, label="95 % band of the line")
    ax.plot(xs, u.line.predict(xs), "C0-", lw=1.2, label=f"Ṙ_jet = {u.c_jet:.3g}·X" + (
        " (through the origin: b_jet = 0 by model selection)" if u.through_origin else f" − {u.b_jet:.3g}"))
    if u.X0 > 0:
        ax.plot([u.X0], [0], "kx", ms=7, label=f"X₀ = b/c = {u.X0:.3g}")
    ax.axhline(0, color="0.5", lw=0.6)
    return _finish(fig, ax, f"X = αH/K_c² ρ_p u_jet^{u.x:g} d_or^{u.y:g} [SI]", "Ṙ_jet [s⁻¹]",
                   f"{r.setup.material}: unification line (c_jet in {u.c_jet_unit()})", "upper left")


def figure_curve(r):
    """Fluidisation curve ΔP₂(u) with the fixed- and fluidised-bed lines and u_mf."""
    import matplotlib.pyplot as plt  # heavy: loaded when a figure is drawn

    c, d = r.curve, r.curve_data
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(d["u"], d["dp"], "o", ms=4, mfc="none", label="ΔP₂ (porous base only)")
    uu = np.linspace(0, float(d["u"].max()) * 1.05, 100)
    ax.plot(uu, c.fixed_line(uu), "C1--", lw=1, label="fixed-bed line")
    ax.plot(uu, c.fluidised_line(uu), "C2--", lw=1, label="fluidised-bed line")
    ax.axvline(c.u_mf, color="k", lw=0.8, label=f"u_mf = {c.u_mf:.4g} m/s")
    ax.set_ylim(0, float(d["dp"].max()) * 1.2)
    return _finish(fig, ax, "superficial velocity u [m s⁻¹]", "bed pressure drop ΔP₂ [Pa]",
                   f"{r.setup.material}: fluidisation curve", "lower right")


def figure_validation_psd(v):
    """Cumulative bed PSD Q3: initial and final measured, final from the PBM (a :class:`ValidationResult`)."""
    import matplotlib  # heavy: loaded when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # heavy: loaded only when a figure is drawn

    e = v.edges_um[1:]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    synth = getattr(v, "synthetic", False)
    final = "final (SYNTHETIC: model + noise)" if synth else "final (measured)"
    for x, lab, st in ((v.x_initial, "initial (measured)", ":"), (v.x_final_measured, final, "-"),
                       (v.x_final_predicted, "final (PBM)", "--")):
        ax.plot(e, np.cumsum(x) / np.sum(x) * 100, st, label=lab)
    ax.set_xscale("log")
    ax.set_xlabel("particle size [um]")
    ax.set_ylabel("cumulative volume Q3 [%]")
    er = v.errors
    ax.set_title(("SYNTHETIC final PSD, pipeline check: " if synth else "") + f"e(d_av) {er['e_d_av_percent']:.1f} %, e(d_Saut) {er['e_d_saut_percent']:.1f} %, "
                 f"max|dQ3| {er['max_abs_dQ3_percent']:.1f} pp", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig
