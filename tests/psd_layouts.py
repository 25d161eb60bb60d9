"""Writers of instrument-export layouts from their description (docs/psd.md), each with its known truth.

Our own code: nothing here is copied from a public file. Every writer takes a distribution (class edges in µm and
fractions), writes the layout as the instrument does, and the truth functions compute what the instrument
would print with the convention the layout's documentation states, in plain numpy, without importing the code
under test (the readers and ``labreduce.psd``). ``WRITERS`` maps a layout name to a writer with default
arguments, ``FORMAT`` the layout name to the reader format expected to read it.
"""
from __future__ import annotations

import math

import numpy as np


# ---------------------------------------------------------------------------------------------- truth

def geometric_grid(lo_um: float, hi_um: float, n_classes: int) -> np.ndarray:
    return np.geomspace(lo_um, hi_um, n_classes + 1)


def lognormal_fractions(edges_um, median_um: float, sigma_ln: float) -> np.ndarray:
    """Volume fractions of a log-normal (median, σ of ln d) in the classes between ``edges_um``, sum 1."""
    z = (np.log(np.asarray(edges_um, float)) - math.log(median_um)) / sigma_ln
    cdf = np.array([0.5 * (1 + math.erf(v / math.sqrt(2))) for v in z])
    f = np.diff(cdf)
    return f / f.sum()


def bimodal_fractions(edges_um, m1, s1, m2, s2, w2) -> np.ndarray:
    return (1 - w2) * lognormal_fractions(edges_um, m1, s1) + w2 * lognormal_fractions(edges_um, m2, s2)


def cumulative(frac) -> np.ndarray:
    """Cumulative fraction undersize at every edge (0 at the first)."""
    return np.concatenate([[0.0], np.cumsum(frac) / np.sum(frac)])


def percentile_log(edges_um, frac, p_pct: float) -> float:
    """Log-linear: ln d linear in Q between class edges."""
    return float(np.exp(np.interp(p_pct / 100, cumulative(frac), np.log(edges_um))))


def percentile_linear(edges_um, frac, p_pct: float) -> float:
    return float(np.interp(p_pct / 100, cumulative(frac), edges_um))


def geometric_centres(edges_um) -> np.ndarray:
    e = np.asarray(edges_um, float)
    return np.sqrt(e[:-1] * e[1:])


def d43(edges_um, vol_frac) -> float:
    c = geometric_centres(edges_um)
    f = np.asarray(vol_frac) / np.sum(vol_frac)
    return float(np.sum(f * c))


def d32(edges_um, vol_frac) -> float:
    c = geometric_centres(edges_um)
    f = np.asarray(vol_frac) / np.sum(vol_frac)
    return float(1 / np.sum(f / c))


def arithmetic_mean_sd(edges_um, frac) -> tuple[float, float]:
    c = geometric_centres(edges_um)
    f = np.asarray(frac) / np.sum(frac)
    m = float(np.sum(f * c))
    return m, float(math.sqrt(np.sum(f * (c - m) ** 2)))


# --------------------------------------------------------------------------------------- Horiba LA-950

def horiba_record(edges_um, frac) -> dict:
    """What the LA-950 prints (docs/psd.md): median/D10/D90 log-interpolated, mean and SD on geometric centres."""
    m, sd = arithmetic_mean_sd(edges_um, frac)
    return {"median_um": percentile_log(edges_um, frac, 50), "mean_um": m, "sd_um": sd,
            "d10_um": percentile_log(edges_um, frac, 10), "d90_um": percentile_log(edges_um, frac, 90)}


def write_horiba(path, records=None, *, n_records=3, edges_um=None, nul=True, delimiter="\t"):
    """A Horiba LA-950 export: statistics with units in the cells, ``Span`` = ``OFF``, then (diameter, q %,
    undersize %) triples, each diameter the **upper** edge of its class (q at the first diameter 0); Latin-1."""
    edges = geometric_grid(0.011, 2500.0, 91) if edges_um is None else np.asarray(edges_um)
    if records is None:
        records = [(f"S-{k + 1}", lognormal_fractions(edges, 20.0 * 1.7 ** k, 0.6 + 0.1 * k))
                   for k in range(n_records)]
    names = ["Median Size", "Mean Size", "Std.Dev.", "Span", "D10", "D90", "Sample Name", "Distribution Base",
             "Diameter(µm)", "q(%)", "UnderSize(%)"]
    n_cls = edges.size
    lines = [delimiter.join(names + [""] * (3 * n_cls - 3))]
    for name, f in records:
        t = horiba_record(edges, f)
        q = np.concatenate([[0.0], 100 * f])
        u = 100 * cumulative(f)
        cells = [f"{t['median_um']:.5f}(µm)", f"{t['mean_um']:.5f}(µm)", f" {t['sd_um']:.5f}(µm)", "OFF",
                 f"{t['d10_um']:.5f}(µm)", f"{t['d90_um']:.5f}(µm)", f'"{name}"', '"Volume"']
        for d, qq, uu in zip(edges, q, u):
            cells += [f"{d:.5g}", f"{qq:.6f}", f"{uu:.6f}"]
        lines.append(delimiter.join(cells))
    raw = ("\r\n".join(lines) + "\r\n").encode("latin-1") + (b"\x00" if nul else b"")
    path.write_bytes(raw)
    return path


# ------------------------------------------------------------------------------- Mastersizer 3000 CSV

def ms3000_truth(edges_um, frac) -> dict:
    """What the MS3000 prints: Dx by log-linear interpolation, D[4,3]/D[3,2] on geometric centres."""
    dx = {p: percentile_log(edges_um, frac, p) for p in (10, 50, 90)}
    return {"dx10_um": dx[10], "dx50_um": dx[50], "dx90_um": dx[90], "d43_um": d43(edges_um, frac),
            "d32_um": d32(edges_um, frac), "span": (dx[90] - dx[10]) / dx[50]}


def write_ms3000_csv(path, frac=None, *, edges_um=None, name="MS3-synthetic", scatter_rows=150,
                     last_density=0.0):
    """A Mastersizer 3000 CSV: key/value block, ``SizeClasses(μm),VolumeDensity(%)`` (sizes the lower class
    edges, the last the top of the range), scatter-data columns of ``scatter_rows`` rows beside it."""
    edges = geometric_grid(0.01, 3500.0, 100) if edges_um is None else np.asarray(edges_um)
    f = lognormal_fractions(edges, 45.0, 0.7) if frac is None else np.asarray(frac)
    t = ms3000_truth(edges, f)
    lines = [f"Sample Name,{name}", "Measurement Date Time,16/12/2026 10:12:44", "Laser Obscuration,8.52",
             f"Dx (10),{t['dx10_um']:.6g}", f"Dx (50),{t['dx50_um']:.6g}", f"Dx (90),{t['dx90_um']:.6g}",
             f'"D [4,3]",{t["d43_um"]:.6g}', f'"D [3,2]",{t["d32_um"]:.6g}', f"Span,{t['span']:.6g}", "",
             "SizeClasses(μm),VolumeDensity(%),Detector,LightIntensity"]
    dens = np.append(100 * f, last_density)
    n = max(edges.size, scatter_rows)
    for k in range(n):
        size = f"{edges[k]:.6g},{dens[k]:.6g}" if k < edges.size else ","
        scatter = f"{k + 1},{1000.0 / (k + 1):.4f}" if k < scatter_rows else ","
        lines.append(f"{size},{scatter}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- CAMSIZER X2, English

def camsizer_truth(edges_um, frac) -> dict:
    """x(Q3 = n %) linear in µm between class edges (the CAMSIZER's own interpolation, docs/psd.md)."""
    return {f"x{p}_um": percentile_linear(edges_um, frac, p) for p in (10, 50, 90)}


def write_camsizer_english(path, frac=None, *, edges_um=None):
    """A CAMSIZER X2 ``.xle`` with English labels (UTF-16 TSV): ``x [µm] at Q3 = 10.0 %``, ``Q3 [%] at x =``,
    shape means ``Mean value SPHT3``, then the ``Size class | [µm] | p3 [%] | Q3 [%] | ...`` table."""
    edges = np.concatenate([[0.0], geometric_grid(20.0, 4000.0, 60)]) if edges_um is None else np.asarray(edges_um)
    f = lognormal_fractions(np.maximum(edges, 1e-9), 360.0, 0.5) if frac is None else np.asarray(frac)
    p3 = np.round(100 * f, 3)
    Q3 = np.cumsum(p3)
    ef = p3 / max(Q3[-1], 1e-12)
    t = camsizer_truth(edges, ef)
    lines = ["sample_en.rdf\ttask.afg\txc_min\t2026/12/16\t10:00\t5 min", "", "Retsch Technology", ""]
    lines += [f"x [µm] at Q3 = {p:.1f} %\t{t[f'x{p}_um']:.2f}" for p in (10, 50, 90)]
    lines += [f"Q3 [%] at x = 1000.00 µm\t{100 * np.interp(1000.0, edges, cumulative(ef)):.1f}",
              "SPAN3\t1.234", "Mv3(x) [µm]\t400.00", "Mean value SPHT3\t0.854", "Mean value b/l3\t0.735", ""]
    lines.append("Size class\t[µm]\tp3 [%]\tQ3 [%]\tq3 [%/µm]\tp0 [%]\tQ0 [%]")
    p0 = np.round(100 * np.full(f.size, 1.0 / f.size), 3)
    for k in range(f.size):
        lines.append(f"{edges[k]:.2f}\t{edges[k + 1]:.2f}\t{p3[k]:.3f}\t{Q3[k]:.3f}\t0.0\t{p0[k]:.3f}\t"
                     f"{np.sum(p0[:k + 1]):.3f}")
    lines += ["", "Shape class\tSPHT3 [%]"]
    path.write_bytes(b"\xff\xfe" + ("\r\n".join(lines) + "\r\n").encode("utf-16-le"))
    return path


# ----------------------------------------------------------------------- Multisizer 4 native .#m4

def sphere_volume(d_um):
    return math.pi / 6 * np.asarray(d_um, float) ** 3


def multisizer_run_truth(volume_edges, counts) -> dict:
    """Statistics on the volume axis: number-weighted mean of the bin-centre volumes, median linear in V."""
    v = np.asarray(volume_edges, float)
    n = np.asarray(counts, float)
    c = 0.5 * (v[:-1] + v[1:])
    mean = float(np.sum(n * c) / n.sum())
    return {"mean_um3": mean, "median_um3": percentile_linear(v, n, 50), "d10_um3": percentile_linear(v, n, 10),
            "d90_um3": percentile_linear(v, n, 90)}


def write_multisizer_run(path, *, v_lo=0.113, v_hi=10.0, n_bins=400, mean_d_um=1.5, cv=0.08, total=25000,
                         xscale=72, seed=5, with_top_height=True):
    """A native Multisizer 4 ``.#m4``: INI sections, ``[#Bindiam]`` n+1 diameters of equal **volume** width,
    ``[#Binheight]`` counts (+ a 0 on the top edge), ``[SizeStats]`` on the volume axis (XScale=72)."""
    rng = np.random.default_rng(seed)
    v_edges = np.linspace(v_lo, v_hi, n_bins + 1)
    d_edges = np.cbrt(6 * v_edges / math.pi)
    d = rng.normal(mean_d_um, cv * mean_d_um, total)
    counts = np.histogram(d, bins=d_edges)[0]
    t = multisizer_run_truth(v_edges, counts)
    heights = list(counts) + ([0] if with_top_height else [])
    lines = ["[common]", "Program=Beckman Coulter Multisizer", "ftype= 300  Multisizer data", "MType= 4",
             "Filename=synthetic_01.#m4", "Operator=tester", "[sample]", "GroupID=BEADS", "SampleID=BEADS",
             "[SPsave0]", f"MinSize= {v_lo:g}", f"MaxSize= {v_hi:g}", f"XScale={xscale}, 0, 0, 0",
             "[instrument]", f"nBins= {n_bins}", "Aperture= 30", "Kd= 38.954",
             "StartTime= 1554890208  10:56:48  10 Apr 2019", "[#Bindiam]"]
    lines += [f"{x:.6g}" for x in d_edges]
    lines += ["[Binunits]", "Units=1, 0, 0, 0", "[#Binheight]"] + [str(int(h)) for h in heights]
    lines += ["[SizeStats]", f"Mean= {t['mean_um3']:.6g}", f"Median= {t['median_um3']:.6g}",
              f"D10= {t['d10_um3']:.6g}", f"D50= {t['median_um3']:.6g}", f"D90= {t['d90_um3']:.6g}",
              f"MinSize= {v_lo:g}", f"MaxSize= {v_hi:g}", f"XScale={xscale}, 0, 0, 0",
              "[SizePctX]", "10", "50", "90", "-1", "[SizePctY]", f"{t['d10_um3']:.6g}", f"{t['median_um3']:.6g}",
              f"{t['d90_um3']:.6g}", "0.113", "[#Pulses5hex]", "127C,9F4,58,615,22"]
    path.write_text("\r\n".join(lines) + "\r\n", encoding="cp1252")
    return path, t, counts, d_edges


# ------------------------------------------------------------------------ LS report, volume table only

def write_ls_report_volume_only(path, frac=None, *, edges_um=None, kind="Diff."):
    """An LS text report that prints no statistics, only a ``Channel`` table of volume % (``Diff.`` per
    channel, or ``Cum. <`` at the lower channel diameters), bounded by ``From`` / ``To``."""
    edges = geometric_grid(0.04, 2000.0, 116) if edges_um is None else np.asarray(edges_um)
    f = lognormal_fractions(edges, 50.0, 1.1) if frac is None else np.asarray(frac)
    lines = ["LS\t14:14  19 Jan 2026", "File name:\tSYNTH_01.$ls", "File ID:\tSYNTH", "Sample ID:\tA",
             "Instrument:\tLS 13 320", "Optical model:\tFraunhofer.rf780z", "", f"From\t{edges[0]:.4f}",
             f"To\t{edges[-1]:g}", "Volume \t100", "", f"Channel\t{kind}", "Diameter\tVolume", "(Lower)\t%", "um\t"]
    vals = 100 * f if kind == "Diff." else 100 * cumulative(f)[:-1]
    lines += [f"{e:.6g}\t{v:.6g}" for e, v in zip(edges[:-1], vals)]
    path.write_text("\r\n".join(lines) + "\r\n", encoding="cp1252")
    return path


WRITERS = {
    "horiba": write_horiba,
    "ms3000_csv": write_ms3000_csv,
    "camsizer_english": write_camsizer_english,
    "multisizer_run": lambda p: write_multisizer_run(p)[0],
    "ls_report_volume": write_ls_report_volume_only,
}
FORMAT = {"horiba": "horiba_la950", "ms3000_csv": "mastersizer3000_csv", "camsizer_english": "camsizer_xle",
          "multisizer_run": "multisizer4_run", "ls_report_volume": "ls_report"}


# ---------------------------------------------------------------------------------- sieve tables

def folk_ward_phi(openings_mm, retained) -> dict:
    """Folk & Ward (1957) as GRADISTAT / G2Sd compute it: cumulative % retained from the coarsest sieve at each
    opening, φ_n (n % coarser) interpolated linearly in φ between openings; the pan (opening 0) holds the rest.
    ``openings_mm`` coarse to fine (pan excluded), ``retained`` one mass per opening plus the pan's last."""
    w = np.asarray(retained, float)
    coarser = 100 * np.cumsum(w[:-1]) / w.sum()  # % coarser than each opening
    ph_open = -np.log2(np.asarray(openings_mm, float))
    # the top class is closed one sieve ratio above the top opening (docs/psd.md), where 0 % is coarser
    top = ph_open[0] - (ph_open[1] - ph_open[0])
    x = np.concatenate([[0.0], coarser])
    y = np.concatenate([[top], ph_open])
    ph = {n: float(np.interp(n, x, y)) for n in (5, 16, 25, 50, 75, 84, 95)}
    mz = (ph[16] + ph[50] + ph[84]) / 3
    sd = (ph[84] - ph[16]) / 4 + (ph[95] - ph[5]) / 6.6
    sk = ((ph[16] + ph[84] - 2 * ph[50]) / (2 * (ph[84] - ph[16]))
          + (ph[5] + ph[95] - 2 * ph[50]) / (2 * (ph[95] - ph[5])))
    kg = (ph[95] - ph[5]) / (2.44 * (ph[75] - ph[25]))
    return {"mean_phi": mz, "sorting_phi": sd, "skewness": sk, "kurtosis": kg}


def write_sieve_wide(path, samples: dict, openings_mm, *, unit="mm", pan_label="<0.063"):
    """A wide sieve table: one size column (``sieve_mm``, ``sieve_um`` or ``phi``), one column of retained
    masses in g per sample, the pan last under ``pan_label``."""
    head = {"mm": "sieve_mm", "um": "sieve_um", "phi": "phi"}[unit]
    names = list(samples)
    lines = [",".join([head] + [f"{n}_g" for n in names])]
    for k, mm in enumerate(openings_mm):
        size = {"mm": f"{mm:g}", "um": f"{1000 * mm:g}", "phi": f"{-math.log2(mm):g}"}[unit]
        lines.append(",".join([size] + [f"{samples[n][k]:g}" for n in names]))
    lines.append(",".join([pan_label] + [f"{samples[n][-1]:g}" for n in names]))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_sieve_long(path, samples: dict, openings_mm, *, percent=True, pan_label="pan"):
    """A long table ``sample,size,proportion`` (size in mm), proportions in % (or masses), pan last."""
    lines = ["sample,size,proportion"]
    for n, w in samples.items():
        w = np.asarray(w, float)
        v = 100 * w / w.sum() if percent else w
        lines += [f"{n},{mm:g},{x:.10g}" for mm, x in zip(openings_mm, v[:-1])]
        lines.append(f"{n},{pan_label},{v[-1]:.10g}")
    path.write_text("\n".join(lines) + "\n")
    return path
