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

from labreduce.core.io import write_text
from labreduce.psd.debris import THESIS_BETAS, debris_psd_fractions

SEED = 20190603
NOISE = 0.02
EDGES_UM = np.geomspace(0.01, 3500.0, 101)  # Mastersizer 3000 result classes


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
        f = debris_psd_fractions(EDGES_UM, {**THESIS_BETAS, "beta": beta}, below_first="renormalise")
        write_text(out / name, size_classes_text(EDGES_UM, noisy(f, rng)))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("raw_data/psd"))
