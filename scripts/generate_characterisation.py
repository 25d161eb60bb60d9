#!/usr/bin/env python
"""Generate the example characterisation data in raw_data/characterisation/ (fixed seed, thesis parameters).

- indentation/F-CLC/*.csv|*.txt: 12 Berkovich indents at 25 mN whose per-indent E and H have exactly the mean and CV
  of Table 2-5 (E = 192.5 GPa, CV 3 %; H = 5.2 GPa, CV 9 %), made by running the Oliver-Pharr relations forward
  (:func:`forward_indent` below, written from the thesis and Oliver and Pharr 1992, not imported from labreduce), sampled at 10 Hz at 5 mN/s with a 5 s hold, with
  depth noise 0.3 nm and load noise 5 µN; plus two 75 mN and one 150 mN indents whose unloading starts with a
  negative slope (depth still growing while the load falls), as the thesis saw at 75 and 150 mN. Half of the
  files are CSV (Depth (nm), Load (mN), Time (s)), half tab-separated TXT (Displacement [um], Force [uN], Time [s]).
- indentation/E-CLC.xlsx: one sheet per indent; 3 satisfactory 25 mN indents (E = 41.4 GPa CV 11 %, H = 2.9 GPa
  CV 20 %, exact sample statistics) and 3 with pop-ins (displacement jumps), as the thesis reports
  ("only 3 indentations were performed satisfactorily").
- porosimetry/porosimetry.csv: 3 runs per material whose envelope densities average exactly Table 2-4
  (3300 and 3000 kg/m³), with bulk density, skeletal density, interparticle and total intrusion volumes.
- edx/edx.csv: 16 spectra per material whose mean fractions are Table 2-1a (Mn 57.5, O 29, C 5, Fe 4 wt%; E-CLC
  63, 26, 4, 3) with the trace elements sharing the rest, and whose mean of per-spectrum Mn/O ratios is the
  printed 2.01 / 2.43 (the spread of O is solved for), so the ratio of means is 1.98 / 2.42 as the spec notes.

Usage: python scripts/generate_characterisation.py [OUT_DIR]   (default raw_data/characterisation)
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import openpyxl
import pandas as pd

from labreduce.core.io import atomic_path, write_text

SEED = 20190701
RATE_N_S = 5e-3  # 5 mN/s loading and unloading (thesis Section 2.3.4.4)
HZ = 10.0
HOLD_S = 5.0
CREEP_M = 3e-9  # depth creep during the hold at peak
NOISE_H_M = 0.3e-9
NOISE_F_N = 5e-6
# Oliver and Pharr (1992) constants of a Berkovich diamond; the sample Poisson ratio is the reduction's default
K_BERKOVICH, EPSILON_BERKOVICH, E_DIAMOND_PA, NU_DIAMOND, NU_SAMPLE = 24.5, 0.75, 1141e9, 0.07, 0.25


def forward_indent(E: float, H: float, F_max: float, m: float = 1.4) -> dict:
    """The Oliver-Pharr relations run forward (Eqs 2-2 to 2-4): A = F_max/H, h_c = √(A/k), 1/E_r = (1 − ν²)/E +
    (1 − ν_i²)/E_i, S = 2 E_r √A/√π, h_max = h_c + ε F_max/S, and the unloading law F = α (h − h_f)^m through
    (h_max, F_max) with slope S: h_f = h_max − m F_max/S, α = F_max/(h_max − h_f)^m (SI). The generator's own copy,
    so the truth does not come from the reduction under test (issue 22)."""
    A = F_max / H
    h_c = math.sqrt(A / K_BERKOVICH)
    E_r = 1.0 / ((1.0 - NU_SAMPLE ** 2) / E + (1.0 - NU_DIAMOND ** 2) / E_DIAMOND_PA)
    S = 2.0 * 1.0 * E_r * math.sqrt(A) / math.sqrt(math.pi)
    h_max = h_c + EPSILON_BERKOVICH * F_max / S
    h_f = h_max - m * F_max / S
    return {"S": S, "h_max": h_max, "h_f": h_f, "alpha": F_max / (h_max - h_f) ** m}


def standardised(rng, n: int) -> np.ndarray:
    """n normal draws rescaled to sample mean 0 and sample SD 1 (so the data have the thesis's mean and CV)."""
    z = rng.standard_normal(n)
    return (z - z.mean()) / z.std(ddof=1)


def indent_curve(rng, E: float, H: float, F_max: float, m: float = 1.4, nose: float = 0.0,
                 pop_in: tuple[float, float] | None = None) -> pd.DataFrame:
    """A load-controlled indent: Kick's-law loading, hold with creep, Oliver-Pharr power-law unloading.

    ``nose`` > 0 makes the depth keep increasing during the first 20 % of unloading (negative slope);
    ``pop_in = (load_N, jump_m)`` adds a displacement jump on the loading branch.
    """
    g = forward_indent(E, H, F_max, m)
    h_max, h_f, alpha = g["h_max"], g["h_f"], g["alpha"]
    t_load = F_max / RATE_N_S
    n_load = int(round(t_load * HZ))
    F_l = np.linspace(0.0, F_max, n_load + 1)
    h_end = h_max - CREEP_M
    if pop_in:
        Fp, J = pop_in
        h_l = (h_end - J) * np.sqrt(F_l / F_max) + J * (F_l >= Fp)
    else:
        h_l = h_end * np.sqrt(F_l / F_max)
    n_hold = int(round(HOLD_S * HZ))
    th = np.arange(1, n_hold + 1) / n_hold
    F_h = np.full(n_hold, F_max)
    h_h = h_end + CREEP_M * (1 - np.exp(-3 * th)) / (1 - np.exp(-3))
    F_u = np.linspace(F_max, 0.0, n_load + 1)[1:]
    h_u = h_f + (F_u / alpha) ** (1 / m)
    if nose:
        h_u = h_u + nose * np.minimum(F_max - F_u, 0.2 * F_max) / g["S"]
    h = np.r_[h_l, h_h, h_u]
    F = np.r_[F_l, F_h, F_u]
    t = np.arange(len(h)) / HZ
    h = h + rng.normal(0, NOISE_H_M, len(h))
    F = np.clip(F + rng.normal(0, NOISE_F_N, len(F)), 0.0, None)
    return pd.DataFrame({"h": h, "F": F, "t": t})


def _csv_text(meta: dict, df: pd.DataFrame) -> str:
    lines = [f"{k}: {v}" for k, v in meta.items()]
    lines.append("Depth (nm),Load (mN),Time (s)")
    lines += [f"{h * 1e9:.3f},{F * 1e3:.5f},{t:.2f}" for h, F, t in zip(df.h, df.F, df.t)]
    return "\n".join(lines) + "\n"


def _txt_text(meta: dict, df: pd.DataFrame) -> str:
    lines = [f"{k}: {v}" for k, v in meta.items()]
    lines.append("Displacement [um]\tForce [uN]\tTime [s]")
    lines += [f"{h * 1e6:.6f}\t{F * 1e6:.2f}\t{t:.2f}" for h, F, t in zip(df.h, df.F, df.t)]
    return "\n".join(lines) + "\n"


def generate_indentation(out: Path, rng) -> None:
    d = out / "indentation" / "F-CLC"
    d.mkdir(parents=True, exist_ok=True)
    n = 12
    E = 192.5e9 * (1 + 0.03 * standardised(rng, n))
    H = 5.2e9 * (1 + 0.09 * standardised(rng, n))
    m = rng.uniform(1.3, 1.5, n)
    meta0 = {"instrument": "Micro Materials NanoTest (synthetic example)", "indenter": "Berkovich",
             "material": "F-CLC"}
    for i in range(n):
        name = f"F-CLC-25mN-{i + 1:02d}"
        df = indent_curve(rng, E[i], H[i], 25e-3, m[i])
        meta = {**meta0, "indent": name, "max_load": "25 mN"}
        if i % 2 == 0:
            write_text(d / f"{name}.csv", _csv_text(meta, df))
        else:
            write_text(d / f"{name}.txt", _txt_text(meta, df))
    for j, F_max in enumerate((75e-3, 75e-3, 150e-3)):
        name = f"F-CLC-{F_max * 1e3:.0f}mN-{j + 1:02d}"
        df = indent_curve(rng, 192.5e9, 5.2e9, F_max, 1.4, nose=2.5)
        write_text(d / f"{name}.csv", _csv_text({**meta0, "indent": name, "max_load": f"{F_max * 1e3:.0f} mN"}, df))

    # E-CLC: one xlsx, one sheet per indent, metadata in two-cell rows above the header
    sheets = {}
    E = 41.4e9 * (1 + 0.11 * standardised(rng, 3))
    H = 2.9e9 * (1 + 0.20 * standardised(rng, 3))
    for i in range(3):
        sheets[f"E-CLC-25mN-{i + 1:02d}"] = indent_curve(rng, E[i], H[i], 25e-3, 1.35)
    for i in range(3):
        sheets[f"E-CLC-25mN-P{i + 1:02d}"] = indent_curve(rng, 41.4e9, 2.9e9, 25e-3, 1.35,
                                                         pop_in=(rng.uniform(8e-3, 18e-3), 150e-9))
    wb = openpyxl.Workbook()
    wb.remove(wb.active)
    for name, df in sheets.items():
        ws = wb.create_sheet(name)
        for k, v in (("material", "E-CLC"), ("indent", name), ("max_load", "25 mN"), ("indenter", "Berkovich")):
            ws.append([k, v])
        ws.append(["Depth (nm)", "Load (mN)", "Time (s)"])
        for h, F, t in zip(df.h, df.F, df.t):
            ws.append([round(h * 1e9, 3), round(F * 1e3, 5), round(t, 2)])
    from datetime import datetime

    wb.properties.creator = "labreduce"
    wb.properties.created = wb.properties.modified = datetime(2020, 1, 1)
    with atomic_path(out / "indentation" / "E-CLC.xlsx", suffix=".xlsx") as tmp:
        wb.save(tmp)


def generate_porosimetry(out: Path, rng) -> None:
    rows = []
    # envelope density (Table 2-4), intraparticle porosity (F-CLC fine 10-100 nm pores, E-CLC much more porous)
    for mat, rho_env, eps_p, eps_bed in (("F-CLC", 3300.0, 0.08, 0.42), ("E-CLC", 3000.0, 0.25, 0.45)):
        env = rho_env * (1 + 0.01 * standardised(rng, 3)) / 1000  # g/ml
        for k in range(3):
            skel = env[k] / (1 - eps_p * (1 + 0.05 * rng.standard_normal()))
            bulk = env[k] * (1 - eps_bed * (1 + 0.03 * rng.standard_normal()))
            v_inter = 1 / bulk - 1 / env[k]
            rows.append({"sample": f"{mat}-Hg-{k + 1}", "material": mat, "bulk_density_g_ml": round(bulk, 5),
                         "skeletal_density_g_ml": round(skel, 5),
                         "interparticle_intrusion_ml_g": round(v_inter, 6),
                         "total_intrusion_ml_g": round(1 / bulk - 1 / skel, 6)})
    d = out / "porosimetry"
    d.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(d / "porosimetry.csv", index=False, lineterminator="\n")


def _edx_material(rng, mat, means: dict, target_ratio: float, n: int = 16) -> list[dict]:
    from scipy.optimize import brentq

    z_o, z_mn, z_fe = standardised(rng, n), standardised(rng, n), standardised(rng, n)
    traces = ("Al", "Si", "K", "Ti", "P", "Na")
    rest = 100 - sum(means.values())
    tw = rng.dirichlet(np.ones(len(traces)) * 30) * rest  # trace elements share the rest (each < 1.5 wt%)

    def build(cv_o):
        O = means["O"] * (1 + cv_o * z_o)
        Mn = means["Mn"] * (1 + 0.02 * z_mn) - 0.5 * (O - means["O"])  # normalised spectra: more O, less Mn
        return O, Mn

    cv = brentq(lambda c: np.mean(build(c)[1] / build(c)[0]) - target_ratio, 0.0, 0.4)
    O, Mn = build(cv)
    Fe = means["Fe"] * (1 + 0.1 * z_fe)
    C = 100 - O - Mn - Fe - tw.sum()  # closes each spectrum to 100 wt% and keeps mean C exact
    rows = []
    for i in range(n):
        r = {"material": mat, "spectrum": f"Spectrum {i + 1}", "Mn": Mn[i], "O": O[i], "C": C[i], "Fe": Fe[i]}
        r.update({el: w for el, w in zip(traces, tw)})
        r = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()}
        r["Total"] = round(sum(v for k, v in r.items() if k not in ("material", "spectrum")), 2)
        rows.append(r)
    return rows


def generate_edx(out: Path, rng) -> None:
    rows = _edx_material(rng, "F-CLC", {"Mn": 57.5, "O": 29.0, "C": 5.0, "Fe": 4.0}, 2.01)
    rows += _edx_material(rng, "E-CLC", {"Mn": 63.0, "O": 26.0, "C": 4.0, "Fe": 3.0}, 2.43)
    d = out / "edx"
    d.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(d / "edx.csv", index=False, lineterminator="\n")


def main(out: str | Path = "raw_data/characterisation") -> Path:
    out = Path(out)
    rng = np.random.default_rng(SEED)
    generate_indentation(out, rng)
    generate_porosimetry(out, rng)
    generate_edx(out, rng)
    return out


if __name__ == "__main__":
    print(main(*sys.argv[1:2]))
