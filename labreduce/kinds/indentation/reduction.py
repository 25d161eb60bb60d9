"""Nano-indentation: Oliver-Pharr analysis of load-displacement curves (thesis Section 2.3.4, Eqs 2-1 to 2-4).

For each curve: the unloading branch is fitted with the power law F = α (h − h_f)^m (Oliver and Pharr 1992), the
stiffness is its slope at the peak, S = dF/dh = m α (h_max − h_f)^(m−1); the contact depth is
h_c = h_max − ε F_max / S (ε = 0.75 for a Berkovich tip); the contact area A = k_ind h_c² (Eq 2-2, k_ind = 24.5 for an
ideal Berkovich); the reduced modulus E_r = (√π / 2) S / √A (Eq 2-1, with an optional Oliver-Pharr β, 1 by
default as in the thesis); the sample modulus from 1/E_r = (1 − ν²)/E + (1 − ν_ind²)/E_ind (Eq 2-3, diamond
E_ind = 1141 GPa, ν_ind = 0.07); and the hardness H = F_max / A (Eq 2-4).

Curves whose initial unloading slope is negative (creep "nose", as the thesis saw at 75 and 150 mN) and curves with
pop-ins (displacement jumps at nearly constant load, as for E-CLC) are flagged and excluded from the means by
default. Means are reported with the coefficient of variation over indents, as Table 2-5: "192.5 (CV=3%)".

References: W.C. Oliver, G.M. Pharr, J. Mater. Res. 7 (1992) 1564-1583; J. Mater. Res. 19 (2004) 3-20;
ISO 14577-1:2015.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import curve_fit

from labreduce.core.errors import Flag, InputError
from labreduce.core.stats import mean_cv

K_BERKOVICH = 24.5  # ideal Berkovich area function A = 24.5 h_c² (Oliver and Pharr 1992)
EPSILON_BERKOVICH = 0.75  # geometry constant for a paraboloid of revolution / Berkovich (Oliver and Pharr 1992)
E_DIAMOND_PA = 1141e9  # diamond indenter modulus (Oliver and Pharr 1992)
NU_DIAMOND = 0.07  # diamond indenter Poisson ratio (Oliver and Pharr 1992)
NU_SAMPLE = 0.25  # sample Poisson ratio: not in the thesis; a typical value for oxide ceramics (a setting)

DEFAULT_SETTINGS = {
    "k_ind": K_BERKOVICH,
    "epsilon": EPSILON_BERKOVICH,
    "beta": 1.0,
    "E_ind_GPa": E_DIAMOND_PA / 1e9,
    "nu_ind": NU_DIAMOND,
    "nu": NU_SAMPLE,
    "fit_lower": 0.2,  # fit the unloading branch from 20 % ...
    "fit_upper": 1.0,  # ... to 100 % of F_max
    "slope_check_fraction": 0.8,  # initial-unloading slope sign from the points above 80 % of F_max
    "hold_tolerance": None,  # load band (fraction of F_max) of the hold at peak; None: 4x the load noise
    "min_unload_drop": 0.5,  # an unloading branch must bring the load below 50 % of F_max
    "min_unload_points": 5,
    "popin_factor": 5.0,  # a depth step > 5x the median of its neighbouring loading steps ...
    "popin_min_fraction": 0.01,  # ... and > 1 % of h_max is a pop-in
    "popin_min_load": 0.1,  # pop-ins are looked for above 10 % of F_max
    "exclude_pop_ins": True,
    "reference_load_mN": 25.0,  # the thesis computes E and H from the 25 mN curves only
}


# ------------------------------------------------------------------------------------------ the relations

def contact_area(h_c: float, k_ind: float = K_BERKOVICH) -> float:
    """Projected contact area, Eq 2-2: A = k_ind h_c² [m²] (h_c in m)."""
    return k_ind * h_c ** 2


def contact_depth(h_max: float, F_max: float, S: float, epsilon: float = EPSILON_BERKOVICH) -> float:
    """Oliver-Pharr contact depth h_c = h_max − ε F_max / S [m] (h in m, F in N, S in N/m)."""
    return h_max - epsilon * F_max / S


def reduced_modulus(S: float, A: float, beta: float = 1.0) -> float:
    """Reduced modulus, Eq 2-1: E_r = (√π / 2) S / (β √A) [Pa]; the thesis has β = 1 (Oliver-Pharr 2004: 1.034)."""
    return math.sqrt(math.pi) / 2.0 * S / (beta * math.sqrt(A))


def sample_modulus(E_r: float, nu: float = NU_SAMPLE, E_ind: float = E_DIAMOND_PA, nu_ind: float = NU_DIAMOND) -> float:
    """Young's modulus of the sample from Eq 2-3, 1/E_r = (1 − ν²)/E + (1 − ν_ind²)/E_ind [Pa].

    Returns NaN when E_r is at or above the indenter's own contribution (no positive E solves Eq 2-3).
    """
    denom = 1.0 / E_r - (1.0 - nu_ind ** 2) / E_ind
    return (1.0 - nu ** 2) / denom if denom > 0 else float("nan")


def reduced_from_sample(E: float, nu: float = NU_SAMPLE, E_ind: float = E_DIAMOND_PA, nu_ind: float = NU_DIAMOND) -> float:
    """Eq 2-3 forward: E_r from the sample modulus E [Pa]."""
    return 1.0 / ((1.0 - nu ** 2) / E + (1.0 - nu_ind ** 2) / E_ind)


def hardness(F_max: float, A: float) -> float:
    """Hardness, Eq 2-4: H = F_max / A [Pa]."""
    return F_max / A


def forward_indent(E: float, H: float, F_max: float, m: float = 1.4, *, k_ind: float = K_BERKOVICH,
                   epsilon: float = EPSILON_BERKOVICH, beta: float = 1.0, nu: float = NU_SAMPLE,
                   E_ind: float = E_DIAMOND_PA, nu_ind: float = NU_DIAMOND) -> dict:
    """The Oliver-Pharr relations run forward: from E, H and F_max the curve geometry that gives them back.

    A = F_max / H; h_c = √(A / k_ind); S = 2 β E_r √A / √π; h_max = h_c + ε F_max / S; the unloading power law with
    exponent m through (h_max, F_max) with slope S has h_f = h_max − m F_max / S and α = F_max / (h_max − h_f)^m.
    All SI. Used by the example-data generator and the round-trip tests.
    """
    A = F_max / H
    h_c = math.sqrt(A / k_ind)
    E_r = reduced_from_sample(E, nu, E_ind, nu_ind)
    S = 2.0 * beta * E_r * math.sqrt(A) / math.sqrt(math.pi)
    h_max = h_c + epsilon * F_max / S
    h_f = h_max - m * F_max / S
    alpha = F_max / (h_max - h_f) ** m
    return {"A": A, "h_c": h_c, "E_r": E_r, "S": S, "h_max": h_max, "h_f": h_f, "alpha": alpha, "m": m}


# ----------------------------------------------------------------------------------------- curve analysis

@dataclass
class UnloadingFit:
    """Power-law fit F = α (h − h_f)^m of an unloading branch (SI units) and its statistics."""

    alpha: float
    h_f: float
    m: float
    S: float  # dF/dh at h_max [N/m]
    S_stderr: float
    m_stderr: float
    h_f_stderr: float
    n: int
    rmse_N: float
    r2: float


def fit_unloading(h: np.ndarray, F: np.ndarray, h_max: float, F_max: float) -> UnloadingFit:
    """Fit F = F0 ((h − h_f)/(h_max − h_f))^m (the Oliver-Pharr power law written about the peak, so the
    parameters are well scaled); α = F0 / (h_max − h_f)^m and S = m F0 / (h_max − h_f)."""
    hs, Fs = 1e9, 1e3  # fit in nm and mN
    x, y = np.asarray(h) * hs, np.asarray(F) * Fs
    hm = h_max * hs

    def model(xx, F0, hf, m):
        return F0 * np.clip((xx - hf) / (hm - hf), 0.0, None) ** m

    span = hm - x.min()
    p0 = [F_max * Fs, x.min() - 0.3 * span, 1.4]
    lo = [0.0, -10 * hm, 1.0]
    hi = [10 * F_max * Fs, x.min() - 1e-9 * max(hm, 1.0), 6.0]
    popt, pcov = curve_fit(model, x, y, p0=p0, bounds=(lo, hi), maxfev=20000, ftol=1e-12, xtol=1e-12, gtol=1e-12)
    F0, hf, m = popt
    # S = m F0 / (hm - hf): delta-method standard error
    d = hm - hf
    grad = np.array([m / d, m * F0 / d ** 2, F0 / d])
    var_S = float(grad @ pcov @ grad) if np.all(np.isfinite(pcov)) else float("nan")
    res = y - model(x, *popt)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    scale = Fs / hs  # mN/nm -> N/m
    return UnloadingFit(alpha=(F0 / Fs) / ((d / hs) ** m), h_f=hf / hs, m=float(m), S=float(m * F0 / d / scale),
                        S_stderr=math.sqrt(var_S) / scale if var_S >= 0 else float("nan"),
                        m_stderr=float(math.sqrt(pcov[2, 2])) if pcov[2, 2] >= 0 else float("nan"),
                        h_f_stderr=float(math.sqrt(pcov[1, 1]) / hs) if pcov[1, 1] >= 0 else float("nan"),
                        n=len(x), rmse_N=float(np.sqrt(np.mean(res ** 2)) / Fs),
                        r2=1 - float(np.sum(res ** 2)) / ss_tot if ss_tot > 0 else float("nan"))


@dataclass
class IndentResult:
    """One indent: the curve's peak, the unloading fit and Eqs 2-1 to 2-4 (SI units)."""

    name: str
    file: str
    sheet: str | None
    material: str
    nominal_load_N: float
    F_max: float
    h_max: float
    S: float = float("nan")
    h_c: float = float("nan")
    A: float = float("nan")
    E_r: float = float("nan")
    E: float = float("nan")
    H: float = float("nan")
    E_stderr: float = float("nan")  # from the fit's S standard error only (delta method)
    H_stderr: float = float("nan")
    fit: UnloadingFit | None = None
    valid: bool = True
    reasons: list[str] = field(default_factory=list)
    pop_ins: list[dict] = field(default_factory=list)
    row_peak: int | None = None
    row_unload_start: int | None = None

    def row(self) -> dict:
        d = {"material": self.material, "indent": self.name, "file": Path(self.file).name, "sheet": self.sheet,
             "nominal_load_mN": self.nominal_load_N * 1e3, "F_max_mN": self.F_max * 1e3,
             "h_max_nm": self.h_max * 1e9, "S_N_m": self.S, "h_c_nm": self.h_c * 1e9, "A_um2": self.A * 1e12,
             "E_r_GPa": self.E_r / 1e9, "E_GPa": self.E / 1e9, "H_GPa": self.H / 1e9,
             "E_fit_se_GPa": self.E_stderr / 1e9, "H_fit_se_GPa": self.H_stderr / 1e9,
             "m": self.fit.m if self.fit else float("nan"), "h_f_nm": self.fit.h_f * 1e9 if self.fit else float("nan"),
             "fit_r2": self.fit.r2 if self.fit else float("nan"), "n_pop_ins": len(self.pop_ins),
             "valid": self.valid, "reasons": "; ".join(self.reasons)}
        return d


def _hold_tolerance(F: np.ndarray, s: dict) -> float:
    """Load band below F_max that still counts as the hold at peak load [N].

    ``hold_tolerance`` None (default): four times the load noise, estimated from the second differences of the
    load (zero for a load ramp at constant rate) as σ = 1.4826 MAD(Δ²F)/√6, and at least 10⁻⁴ F_max. A number is
    a fraction of F_max.
    """
    F_max = float(np.max(F))
    if s.get("hold_tolerance") is not None:
        return float(s["hold_tolerance"]) * F_max
    d2 = np.diff(F, 2)
    sigma = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6) if len(d2) else 0.0
    return max(4 * sigma, 1e-4 * F_max)


def _segment(curve, s: dict) -> tuple[int, int, int]:
    """Indices (peak, start of unloading, end of unloading) of a curve; raise when there is no unloading branch."""
    F = curve.load_N
    i_pk = int(np.argmax(F))
    F_max = F[i_pk]
    thr = F_max - _hold_tolerance(F, s)
    # the last point of the hold at peak load (a noisy hold may dip below the band and come back)
    i_u = i_pk + int(np.nonzero(F[i_pk:] >= thr)[0][-1])
    i_end = i_u + int(np.argmin(F[i_u:]))
    n_unload = i_end - i_u + 1
    where = {"file": str(curve.file), "sheet": curve.sheet}
    if n_unload < s["min_unload_points"] or F[i_end] > F_max * (1 - s["min_unload_drop"]):
        raise InputError("curve has no unloading branch (the load does not fall after its peak)",
                         expected=f"at least {s['min_unload_points']} rows after the peak, down to below "
                                  f"{(1 - s['min_unload_drop']) * 100:.0f} % of the peak load",
                         got=f"{n_unload} row(s) after the peak, lowest load {F[i_end] / F_max * 100:.0f} % of peak",
                         row=int(curve.rows[-1]), **where)
    return i_pk, i_u, i_end


def _pop_ins(curve, i_pk: int, h_max: float, s: dict) -> list[dict]:
    """Displacement jumps on the loading branch above ``popin_min_load`` × F_max: a depth step far above the
    median of its neighbouring steps (at 5 mN/s load control a pop-in is a step in h at nearly constant F).
    The first part of the branch is skipped, where h ∝ √F makes the steps naturally large."""
    h, F = curve.depth_m[: i_pk + 1], curve.load_N[: i_pk + 1]
    if len(h) < 8:
        return []
    dh = np.diff(h)
    med = pd.Series(np.abs(dh)).rolling(9, center=True, min_periods=3).median().to_numpy()
    F_max = float(F.max())
    out = []
    for i in range(len(dh)):
        if F[i] < s["popin_min_load"] * F_max:
            continue
        nb = np.r_[np.abs(dh[max(0, i - 4): i]), np.abs(dh[i + 1: i + 5])]
        ref = float(np.median(nb)) if len(nb) else med[i]
        if dh[i] > s["popin_factor"] * ref and dh[i] > s["popin_min_fraction"] * h_max:
            out.append({"row": int(curve.rows[i + 1]), "load_mN": float(F[i + 1] * 1e3),
                        "jump_nm": float(dh[i] * 1e9)})
    return out


def analyse_curve(curve, settings: dict | None = None) -> tuple[IndentResult, list[Flag]]:
    """Oliver-Pharr analysis of one :class:`~labreduce.readers.indentation.IndentCurve` (Eqs 2-1 to 2-4)."""
    s = {**DEFAULT_SETTINGS, **(settings or {})}
    flags: list[Flag] = []
    i_pk, i_u, i_end = _segment(curve, s)
    h, F = curve.depth_m, curve.load_N
    F_max, h_max = float(F[i_pk]), float(h[i_u])
    nominal = curve.nominal_max_load_N if curve.nominal_max_load_N else round(F_max * 1e3) / 1e3
    res = IndentResult(name=curve.name, file=str(curve.file), sheet=curve.sheet, material=curve.material or "?",
                       nominal_load_N=float(nominal), F_max=F_max, h_max=h_max, row_peak=int(curve.rows[i_pk]),
                       row_unload_start=int(curve.rows[i_u]))
    where = f"{curve.label} ({res.material}, {nominal * 1e3:g} mN)"
    hu, Fu = h[i_u: i_end + 1], F[i_u: i_end + 1]
    # sign of the initial unloading slope: a linear fit through the top of the unloading branch
    top = Fu >= s["slope_check_fraction"] * F_max
    if top.sum() >= 3 and np.ptp(hu[top]) > 0:
        slope0 = float(np.polyfit(hu[top], Fu[top], 1)[0])
    else:
        slope0 = float("inf") if hu[0] > hu[-1] else float("-inf")
    if not slope0 > 0:
        res.valid = False
        res.reasons.append("negative unloading slope")
        flags.append(Flag("negative_unloading_slope", where,
                          f"initial unloading slope dF/dh = {slope0:.3g} N/m is not positive (depth grows while the "
                          f"load falls: creep or thermal drift); Oliver-Pharr analysis not possible, indent excluded",
                          level="warning", extra={"row": res.row_unload_start}))
    res.pop_ins = _pop_ins(curve, i_pk, h_max, s)
    for p in res.pop_ins:
        flags.append(Flag("pop_in", where, f"displacement jump of {p['jump_nm']:.0f} nm at {p['load_mN']:.1f} mN "
                          f"(row {p['row']})" + ("; indent excluded" if s["exclude_pop_ins"] else ""),
                          level="warning", extra=p))
    if res.pop_ins and s["exclude_pop_ins"]:
        res.valid = False
        res.reasons.append("pop-in")
    if slope0 > 0:
        sel = (Fu >= s["fit_lower"] * F_max) & (Fu <= s["fit_upper"] * F_max + 1e-15)
        if sel.sum() < 4:
            raise InputError("too few unloading points in the fit range", expected="at least 4",
                             got=int(sel.sum()), file=str(curve.file), sheet=curve.sheet, row=res.row_unload_start)
        try:
            fit = fit_unloading(hu[sel], Fu[sel], h_max, F_max)
        except (RuntimeError, ValueError) as e:
            res.valid = False
            res.reasons.append("unloading fit failed")
            flags.append(Flag("fit_failed", where, f"power-law fit of the unloading branch failed: {e}"))
            return res, flags
        res.fit, res.S = fit, fit.S
        if not 1.1 <= fit.m <= 2.0:  # Oliver and Pharr (1992) found 1.2-1.6 for a Berkovich tip
            flags.append(Flag("unusual_unloading_exponent", where, f"power-law exponent m = {fit.m:.2f} outside "
                              "1.1-2.0 (Berkovich tips give 1.2-1.6); check the unloading branch", level="info"))
        if np.isfinite(fit.r2) and fit.r2 < 0.995:
            flags.append(Flag("poor_unloading_fit", where, f"power-law fit of the unloading branch has R² = "
                              f"{fit.r2:.4f} (< 0.995)"))
        res.h_c = contact_depth(h_max, F_max, fit.S, s["epsilon"])
        if not res.h_c > 0:
            res.valid = False
            res.reasons.append("contact depth not positive")
            flags.append(Flag("bad_contact_depth", where, f"h_c = {res.h_c * 1e9:.1f} nm ≤ 0"))
            return res, flags
        res.A = contact_area(res.h_c, s["k_ind"])
        res.E_r = reduced_modulus(fit.S, res.A, s["beta"])
        res.E = sample_modulus(res.E_r, s["nu"], s["E_ind_GPa"] * 1e9, s["nu_ind"])
        res.H = hardness(F_max, res.A)
        if np.isfinite(fit.S_stderr):
            # S enters h_c, A, E_r, E and H: propagate its fit standard error by a central difference
            def e_h(S):
                A = contact_area(contact_depth(h_max, F_max, S, s["epsilon"]), s["k_ind"])
                return (sample_modulus(reduced_modulus(S, A, s["beta"]), s["nu"], s["E_ind_GPa"] * 1e9, s["nu_ind"]),
                        hardness(F_max, A))
            dS = 1e-6 * fit.S
            (E1, H1), (E2, H2) = e_h(fit.S + dS), e_h(fit.S - dS)
            res.E_stderr = abs(E1 - E2) / (2 * dS) * fit.S_stderr
            res.H_stderr = abs(H1 - H2) / (2 * dS) * fit.S_stderr
        if not np.isfinite(res.E):
            res.valid = False
            res.reasons.append("E_r above the indenter's compliance limit")
            flags.append(Flag("modulus_undefined", where, "no positive E satisfies Eq 2-3 for this E_r"))
    return res, flags


# ---------------------------------------------------------------------------------------------- statistics

def table_2_5_text(mean: float, cv: float, decimals: int = 1) -> str:
    """Format as Table 2-5: ``'192.5 (CV=3%)'``."""
    if not np.isfinite(mean):
        return "n/a"
    if not np.isfinite(cv):
        return f"{mean:.{decimals}f} (n=1)"
    return f"{mean:.{decimals}f} (CV={cv * 100:.0f}%)"


def group_statistics(indents: list[IndentResult]) -> list[dict]:
    """Mean and CV of E, H and E_r over the valid indents of every (material, nominal maximum load) group."""
    out = []
    keys = sorted({(r.material, round(r.nominal_load_N * 1e3, 3)) for r in indents})
    for mat, load_mN in keys:
        members = [r for r in indents if r.material == mat and round(r.nominal_load_N * 1e3, 3) == load_mN]
        ok = [r for r in members if r.valid]
        E = mean_cv([r.E / 1e9 for r in ok])
        H = mean_cv([r.H / 1e9 for r in ok])
        out.append({"material": mat, "nominal_load_mN": load_mN, "n_indents": len(members), "n_valid": len(ok),
                    "E_GPa": E, "H_GPa": H,
                    "E_r_GPa": mean_cv([r.E_r / 1e9 for r in ok]),
                    "E_over_H": E["mean"] / H["mean"] if H["n"] and H["mean"] else float("nan"),
                    "indents": [r.name for r in ok]})
    return out


def material_groups(groups: list[dict], reference_load_mN: float | None) -> dict[str, dict]:
    """Per material the group that gives the material's E and H: the reference load (25 mN, as the thesis) when
    it has valid indents, else the load with most valid indents."""
    by_mat: dict[str, dict] = {}
    for g in groups:
        if g["n_valid"] == 0:
            continue
        cur = by_mat.get(g["material"])
        is_ref = reference_load_mN is not None and abs(g["nominal_load_mN"] - float(reference_load_mN)) < 1e-6
        if cur is None or is_ref or (not cur.get("_ref") and g["n_valid"] > cur["n_valid"]):
            by_mat[g["material"]] = {**g, "_ref": is_ref}
    return {k: {kk: vv for kk, vv in v.items() if kk != "_ref"} for k, v in by_mat.items()}
