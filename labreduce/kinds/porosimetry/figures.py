"""Figure of a mercury porosimetry reduction: bulk, envelope and skeletal density per material (Table 2-4)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


def densities_figure(material_values: dict[str, dict]):
    """Bars of the mean bulk, envelope and skeletal density [kg/m³] per material with ± SD over runs
    (``material_values``: :meth:`PorosimetryResult.material_values`)."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    mats = sorted(material_values)
    w = 0.25
    for k, (q, lab) in enumerate((("bulk_density_kg_m3", "bulk"), ("envelope_density_kg_m3", "envelope"),
                                  ("skeletal_density_kg_m3", "skeletal"))):
        means = [material_values[m][q]["mean"] for m in mats]
        sds = [np.nan_to_num(material_values[m][q]["sd"]) for m in mats]
        ax.bar(np.arange(len(mats)) + (k - 1) * w, means, w, yerr=sds, capsize=3, label=lab)
    ax.set_xticks(range(len(mats)), mats)
    ax.set_ylabel("density [kg/m³]")
    ax.set_xlabel("material [-]")
    ax.legend(fontsize=8)
    ax.set_title("Mercury porosimetry densities (mean ± SD over runs)")
    return fig
