#!/usr/bin/env python
"""Generate the example PSD files in raw_data/psd/ (fixed seed, thesis parameters).

- debris_filter_fines_55ms.txt: the jet/bubbling-bed debris PSD of the thesis (two beta functions, Table 6-1:
  e_a 1.64 / 3.07, e_b 49.83 / 4.78, d_max 80 µm; β = 0.92 at 55 m/s, Eq 6-61/6-62) as a Mastersizer 3000
  "Size Classes (µm) / Volume Density (%)" export on the instrument's 100 log classes 0.01-3500 µm, with 2 %
  multiplicative measurement noise.
- debris_cyclone_catchpot.txt: the cyclone debris PSD (β = 0.3, Sec. 6.2.7.3), same format and noise.

Usage: python scripts/generate_psd.py [OUT_DIR]   (default raw_data/psd)
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.special import betainc

from labreduce.core.io import write_text

SEED = 20190603
NOISE = 0.02
EDGES_UM = np.geomspace(0.01, 3500.0, 101)  # Mastersizer 3000 result classes
THESIS_BETAS = {"e_a1": 1.64, "e_b1": 49.83, "e_a2": 3.07, "e_b2": 4.78, "d_max_um": 80.0}  # Table 6-1


def debris_fractions(edges_um, beta: float, p=THESIS_BETAS) -> np.ndarray:
    """Class mass fractions of x = β x_beta1 + (1 − β) x_beta2 (Eqs 6-60, 6-61), each beta the density of
    Beta(e_a + 1, e_b + 1) in d/d_max, so its CDF is the regularised incomplete beta function; renormalised over
    the classes. Written here from the thesis, not imported from labreduce.psd (issue 22)."""
    z = np.clip(np.minimum(np.asarray(edges_um, float), p["d_max_um"]) / p["d_max_um"], 0.0, 1.0)
    F = beta * betainc(p["e_a1"] + 1.0, p["e_b1"] + 1.0, z) + (1.0 - beta) * betainc(p["e_a2"] + 1.0,
                                                                                    p["e_b2"] + 1.0, z)
    f = np.maximum(np.diff(F), 0.0)
    return f / f.sum()


def size_classes_text(edges, fractions) -> str:
    pct = 100.0 * fractions
    rows = [f"{x:.6g}\t{v:.6f}" for x, v in zip(edges[:-1], pct)] + [f"{edges[-1]:.6g}\t0.000000"]
    return "Size Classes (µm)\tVolume Density (%)\n" + "\n".join(rows) + "\n"


def noisy(fractions, rng):
    f = fractions * np.exp(rng.normal(0.0, NOISE, fractions.size))
    return f / f.sum()


def main(out: Path) -> None:
    rng = np.random.default_rng(SEED)
    for name, beta in (("debris_filter_fines_55ms.txt", 0.92), ("debris_cyclone_catchpot.txt", 0.3)):
        f = debris_fractions(EDGES_UM, beta)
        write_text(out / name, size_classes_text(EDGES_UM, noisy(f, rng)))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("raw_data/psd"))
