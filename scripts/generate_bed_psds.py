"""Generate the example bed PSD exports of the jet campaign (EXP 1, F-CLC) for ``labreduce pbm validate``.

Writes ``raw_data/jet/bed_psd/initial.csv`` and ``final.csv`` (two columns: ``size_um`` = upper class edge of a
laser-diffraction class, ``volume_percent`` in that class; 82 classes to 735 µm, 20 per decade, as Table 6-2) and
the same initial PSD as package data ``labreduce/pbm/data/validation_initial_psd.csv`` (the ``validation`` case).

Initial PSD: a mixture of two log-normal volume distributions, the coarse mode from the F-CLC sieve statistics
(Table 2-3: d50 271 µm, d10 170 µm, d90 341 µm) and a fines mode (median 20 µm, σ_g 2), weighted so that the
Sauter diameter is the laser-diffraction 126.1 µm of Table 6-2. Final PSD: SYNTHETIC - the PBM's own prediction
(fast scheme, thesis Table 6-2 kernels, the campaign's EXP 1 history) with 3 % multiplicative noise; it exercises
the validation pipeline and is not a measurement (the thesis's measured final PSD is printed only in Fig 6-12).

    python scripts/generate_bed_psds.py
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy import optimize, stats

# The final PSD is by design the PBM's own prediction (SYNTHETIC, see above): this generator needs the PBM and is
# exempt by name in tests/test_scripts_independent.py. The initial PSD's truth (its Sauter diameter) is computed
# here, not by labreduce.
from labreduce.kinds.jet.validation import validate
from labreduce.pbm import cases

ROOT = Path(__file__).resolve().parents[1]
SEED = 20190204


def write_psd(path: Path, edges_um, x, header: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# {header}", "size_um,volume_percent"]
    for hi, v in zip(edges_um[1:], x):
        lines.append(f"{hi:.6g},{v * 100:.6f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def lognormal_fractions(edges_um, median, sigma_g):
    e = np.maximum(np.asarray(edges_um, float), 1e-12)
    c = stats.norm.cdf((np.log(e) - math.log(median)) / math.log(sigma_g))
    c[0] = 0.0
    return np.diff(c)


def d_saut_um(edges_um, x) -> float:
    """Sauter diameter 1 / Σ (x_i / d_i) [µm] at the arithmetic class midpoints."""
    e = np.asarray(edges_um, float)
    x = np.asarray(x, float) / np.sum(x)
    return float(1.0 / (x / (0.5 * (e[1:] + e[:-1]))).sum())


def initial_psd(edges_um):
    """The initial bed PSD: coarse and fines log-normal modes mixed to the Sauter diameter 126.1 µm of Table 6-2."""
    s_coarse = math.exp(math.log(341 / 170) / (2 * 1.2816))
    coarse = lognormal_fractions(edges_um, 271.0, s_coarse)
    fines = lognormal_fractions(edges_um, 20.0, 2.0)

    def mix(w):
        x = (1 - w) * coarse / coarse.sum() + w * fines / fines.sum()
        return x / x.sum()

    w = optimize.brentq(lambda w: d_saut_um(edges_um, mix(w)) - 126.1, 1e-6, 0.9, xtol=1e-14)
    return mix(w), w


def main() -> int:
    edges = np.asarray(cases.validation_edges_um())
    x0, w = initial_psd(edges)
    out = ROOT / "raw_data" / "jet" / "bed_psd"
    hdr = (f"EXP 1 F-CLC bed before the campaign (generated: coarse log-normal d50 271 um + {w * 100:.2f} % fines "
           f"mode, d32 126.1 um; scripts/generate_bed_psds.py)")
    write_psd(out / "initial.csv", edges, x0, hdr)
    write_psd(ROOT / "labreduce" / "pbm" / "data" / "validation_initial_psd.csv", edges, x0, hdr)
    res = validate(out / "initial.csv", out / "initial.csv", ROOT / "raw_data" / "jet" / "EXP1_F-CLC.xlsx",
                   scheme="fast", dt=60.0)
    rng = np.random.default_rng(SEED)
    xf = res.x_final_predicted * np.exp(rng.normal(0.0, 0.03, size=len(res.x_final_predicted)))
    xf = xf / xf.sum()
    write_psd(out / "final.csv", edges, xf,
              "EXP 1 F-CLC bed after 67 days - SYNTHETIC (PBM prediction, thesis kernels, + 3 % noise; "
              "scripts/generate_bed_psds.py)")
    print(f"wrote {out / 'initial.csv'}, {out / 'final.csv'} (fines weight {w:.4f}; predicted d32 "
          f"{res.errors['d_saut_sim_um']:.2f} um)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
