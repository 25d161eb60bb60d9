"""Figure of an EDX reduction: mean element mass fractions per material, and the Mn/O ratio of every spectrum
against the stoichiometric manganese oxides (Table 2-1)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from labreduce.kinds.edx.reduction import MANGANESE_OXIDES, stoichiometric_mn_o


def composition_figure(spectra: pd.DataFrame, material_values: dict[str, dict], elements: list[str]):
    """Left: mean wt% of each element per material (± SD over spectra); right: Mn/O mass ratio [-] of every
    spectrum, with the stoichiometric oxides between 1.5 and 3.6 as dashed lines."""
    mv, els = material_values, elements
    fig, axs = plt.subplots(1, 2, figsize=(7.0, 3.4), gridspec_kw={"width_ratios": [2, 1]})
    w = 0.8 / max(len(mv), 1)
    for k, (m, v) in enumerate(mv.items()):
        axs[0].bar(np.arange(len(els)) + k * w, [v["elements_wt_pct"][e]["mean"] for e in els], w,
                   yerr=[np.nan_to_num(v["elements_wt_pct"][e]["sd"]) for e in els], capsize=2, label=m)
        axs[1].plot(np.full(v["n_spectra"], k), (spectra.loc[spectra.material == m, "Mn"]
                                                 / spectra.loc[spectra.material == m, "O"]), "o", ms=3)
    axs[0].set_xticks(np.arange(len(els)) + w * (len(mv) - 1) / 2, els)
    axs[0].set_ylabel("mass fraction [wt%]")
    axs[0].set_xlabel("element [-]")
    axs[0].legend(fontsize=8)
    for ox in MANGANESE_OXIDES:
        r = stoichiometric_mn_o(ox)
        if 1.5 < r < 3.6:
            axs[1].axhline(r, lw=0.6, ls="--", color="grey")
            axs[1].text(len(mv) - 0.5, r, ox, fontsize=7, va="bottom")
    axs[1].set_xticks(range(len(mv)), list(mv))
    axs[1].set_xlim(-0.5, len(mv) - 0.2)
    axs[1].set_ylabel("Mn/O mass ratio per spectrum [-]")
    axs[1].set_xlabel("material [-]")
    fig.tight_layout()
    return fig
