"""Figures of a nano-indentation reduction: load-displacement curves per material with their unloading fits, and
E and H of every valid indent (thesis Section 2.3.4)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from labreduce.kinds.indentation.reduction import IndentResult


def curves_figure(indents: list[IndentResult], curves: list, material: str):
    """Load F [mN] against depth h [nm] of every indent of ``material``; dashed: the fitted power law
    F = α (h − h_f)^m from h_f to h_max; dotted: excluded indents."""
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for r, c in zip(indents, curves):
        if r.material != material:
            continue
        style = "-" if r.valid else ":"
        ax.plot(c.depth_m * 1e9, c.load_N * 1e3, style, lw=0.9,
                label=f"{r.name} ({r.nominal_load_N * 1e3:g} mN)" + ("" if r.valid else " excl."))
        if r.fit is not None:
            hh = np.linspace(max(r.fit.h_f, 0) + 1e-12, r.h_max, 60)
            ax.plot(hh * 1e9, r.fit.alpha * (hh - r.fit.h_f) ** r.fit.m * 1e3, "--", color="k", lw=0.6)
    ax.set_xlabel("depth h [nm]")
    ax.set_ylabel("load F [mN]")
    ax.set_title(f"{material}: load-displacement curves (dashed: power-law unloading fits)")
    if len(ax.lines) <= 24:
        ax.legend(fontsize=7, ncol=2)
    return fig


def modulus_hardness_figure(indents: list[IndentResult], materials: list[str]):
    """E [GPa] and H [GPa] of every valid indent per material, with the mean ± SD (ddof = 1) beside them."""
    fig, axs = plt.subplots(1, 2, figsize=(7.0, 3.5))
    for k, (attr, lab) in enumerate((("E", "E [GPa]"), ("H", "H [GPa]"))):
        for j, mat in enumerate(materials):
            vals = [getattr(r, attr) / 1e9 for r in indents if r.material == mat and r.valid]
            axs[k].plot(np.full(len(vals), j) + np.linspace(-0.1, 0.1, max(len(vals), 1))[: len(vals)],
                        vals, "o", ms=4)
            if vals:
                axs[k].errorbar(j + 0.25, np.mean(vals), yerr=np.std(vals, ddof=1) if len(vals) > 1 else 0,
                                fmt="s", color="k", capsize=3)
        axs[k].set_xticks(range(len(materials)), materials)
        axs[k].set_xlabel("material [-]")
        axs[k].set_ylabel(lab)
    fig.suptitle("Valid indents (square: mean ± SD)")
    fig.tight_layout()
    return fig
