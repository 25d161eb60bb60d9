"""The thesis's published kernels (Tables 3-3, 3-4, 5-5, 6-1, 6-2, 6-4), so the PBM runs without a campaign.

Every parameter carries the table or equation it comes from. Two cases:

- ``"simulation"`` (default): Table 6-4, the FB/CFB simulations of Sec. 6.3.2.
- ``"validation"``: Table 6-2, the 67-day validation against EXP 1 (C_bb = 4.85e-4, u_mf = 0.020 m/s; no cyclone
  in that run, so the cyclone kernel of Table 6-4 is still included for completeness).

Corrections of misprints (see docs/decisions.md): b_sp = 2.32e-5 (Table 6-2 prints 2.32e5; Tables 3-3 and 6-4 and
the 60 µm minimum mother size need 2.32e-5); b_cyc is dimensionless (Table 6-4 prints s⁻¹, but R_cyc is an extent
per pass); u_cyc0 uses the exponent +1/3 (Eq 4-4 prints −1/3).
"""
from __future__ import annotations

from labreduce import __version__
from labreduce.kernels.format import from_entries
from labreduce.kernels.model import KernelSet, utc_now
from labreduce.psd.debris import BETA_CYCLONE, C_BETA, THESIS_BETAS

F_CLC = "F-CLC"
E_CLC = "E-CLC"
REFERENCE = ("Particle Attrition in Circulating Fluidised Bed Systems, PhD thesis (Univ. Leeds / IFP Energies "
             "Nouvelles); values as printed in the tables named per parameter")


def _p(value, unit, source):
    return {"value": value, "unit": unit, "source": source}


def _r(lo, hi, unit):
    """A validity range."""
    return {"min": lo, "max": hi, "unit": unit}


def _n(value, source):
    """A dimensionless parameter (exponents, shape parameters, weights)."""
    return _p(value, "dimensionless", source)


def _entries(case: str) -> list[dict]:
    if case not in ("simulation", "validation"):
        raise ValueError(f"case must be 'simulation' (Table 6-4) or 'validation' (Table 6-2), got {case!r}")
    table = "Table 6-4" if case == "simulation" else "Table 6-2"
    alpha = _p(2.69e-5, "m^2/J", f"{table}; Table 3-3")
    rho = _p(3300.0, "kg/m^3", "Table 6-2; Table 2-4")
    room = {"T": _r(15.0, 30.0, "degC")}
    single = {
        "type": "single_particle", "name": "single_particle", "material": F_CLC, "equation": "Eq 3-14 / 4-46",
        "parameters": {"alpha_H_Kc2": alpha,
                       "b_sp": _n(2.32e-5, "Table 3-3; Table 6-4 (Table 6-2 misprints 2.32e5)"),
                       "rho_p": rho},
        "validity": {"v_p": _r(2.0, 26.0, "m/s"),
                     "d_p": _r(180.0, 400.0, "um"),
                     "theta": _r(30.0, 90.0, "deg")},
        "source": "thesis",
        "notes": "washed F-CLC, SPIT normal and inclined impacts (Sec. 3.4); v_p0 of Table 3-3 from Eq 3-14",
    }
    single_e = {
        "type": "single_particle", "name": "single_particle:E-CLC", "material": E_CLC,
        "equation": "Eq 3-14 / 4-46",
        "parameters": {"alpha_H_Kc2": _p(1.05e-4, "m^2/J", "Table 3-4"),
                       "b_sp": _n(1.30e-4, "Table 3-4"),
                       "rho_p": _p(3000.0, "kg/m^3", "Table 2-4")},
        "validity": {"v_p": _r(2.0, 26.0, "m/s"),
                     "d_p": _r(125.0, 250.0, "um")},
        "source": "thesis", "notes": "washed E-CLC (Sec. 3.4.2); not used by the F-CLC PBM runs",
    }
    jet = {
        "type": "jet", "name": "jet", "material": F_CLC, "equation": "Eq 5-25 / 6-43",
        "parameters": {"alpha_H_Kc2": alpha,
                       "c_jet": _p(5.53e-7, "m^-0.7/s", f"{table} (Ch. 5 text 5.54e-7, Table 5-5 5.5e-7)"),
                       "b_jet": _p(1.10e-9, "1/s", "Table 6-4"),
                       "x": _n(2.0, f"{table}; Table 5-5"),
                       "y": _n(1.7, f"{table}; Table 5-5"),
                       "rho_p": rho,
                       "u_jet0": _p(13.5, "m/s", "Table 6-2; Table 5-5"),
                       "d_or_ref": _p(5.0, "mm", "derived: b_jet gives 13.52 m/s at 5 mm (ch5 spec §12)")},
        "validity": {"u_jet": _r(30.0, 55.0, "m/s"), "d_or": _r(3.0, 5.0, "mm"),
                     "n_or": _r(1.0, 1.0, "dimensionless"), **room},
        "source": "thesis",
        "notes": "EXP 1, full-PSD F-CLC batch, single jet (Sec. 5.4); the fitted line with intercept -b_jet, "
                 "zero below u_jet0 (Eq 6-43 as printed has no intercept: evaluate with form='gated')",
    }
    if case == "simulation":
        bb_params = {"alpha_H_Kc2": alpha, "c_bb": _p(1.25e-3, "kg/(m*s^2)", "Table 6-4"),
                     "u_mf": _p(0.086, "m/s", "Table 6-4")}
        bb_notes = ("Table 6-4 value; its origin is not explained in the thesis (Table 6-2's 4.85e-4 reproduces "
                    "the measured 2.9e-9 1/s of Table 5-5)")
    else:
        bb_params = {"alpha_H_Kc2": alpha, "c_bb": _p(4.85e-4, "kg/(m*s^2)", "Table 6-2"),
                     "u_mf": _p(0.020, "m/s", "Table 6-2")}
        bb_notes = "reproduces the measured 2.9e-9 1/s (Table 5-5) at u_sup 0.243, u_mf 0.020 m/s"
    bb = {
        "type": "bubbling_bed", "name": "bubbling_bed", "material": F_CLC, "equation": "Eq 6-54",
        "parameters": bb_params,
        "validity": {"u_sup": _r(0.243, 0.243, "m/s"), **room},
        "source": "thesis",
        "notes": "measured at one superficial velocity (0.243 m/s, porous base only, EXP 1); " + bb_notes,
    }
    cyc = {
        "type": "cyclone", "name": "cyclone", "material": F_CLC, "equation": "Eq 4-3 / 6-69",
        "parameters": {"alpha_H_Kc2": alpha,
                       "c_cyc": _p(1.67e-6, "kg*s/m^2", "Table 6-4"),
                       "b_cyc": _n(4.95e-5, "Table 6-4 (printed in s^-1; an extent per pass is "
                                   "dimensionless)"),
                       "exp_u": _n(3.0, "Eq 4-3 / 6-69; Table 4-2"),
                       "exp_d": _n(-1.0, "Eq 4-3 / 6-69; Table 4-2"),
                       "exp_mu": _n(-0.2, "Eq 4-3 / 6-69; Table 4-2")},
        "validity": {"u_cyc_in": _r(12.0, 24.0, "m/s"), "d_p": _r(180.0, 400.0, "um"),
                     "mu": _r(0.1, 1.0, "dimensionless"), **room},
        "source": "thesis",
        "notes": "Stairmand cyclone, narrow sieve cuts of F-CLC, 20 passes (Ch. 4, Sec. 7.1.2); u_cyc0 from Eq 4-4 "
                 "with exponent +1/3",
    }
    # Table 6-1 values are those of the psd layer's debris PSD (one source)
    betas = {**{k: _n(THESIS_BETAS[k], "Table 6-1") for k in ("e_a1", "e_b1", "e_a2", "e_b2")},
             "d_max": _p(THESIS_BETAS["d_max_um"], "um", "Table 6-1; Sec. 6.2.5.3")}
    debris_bed = {
        "type": "debris_psd", "name": "debris_psd_bed", "material": F_CLC, "equation": "Eq 6-60 to 6-62",
        "parameters": {**betas, "c_beta": _n(C_BETA, "Eq 6-62 (beta 0.92 at X_jet 0.26)")},
        "validity": {"d_p": _r(0.0, 80.0, "um")},
        "source": "thesis",
        "notes": "jet and bubbling-bed debris: filter fines at 55 m/s (EXP 1), laser diffraction, deconvolved into "
                 "two beta functions; integer parts of e_a, e_b in the factorials (Sec. 6.2.5.3)",
    }
    debris_cyc = {
        "type": "debris_psd", "name": "debris_psd_cyclone", "material": F_CLC, "equation": "Eq 6-60, 6-61",
        "parameters": {**betas, "beta": _n(BETA_CYCLONE, "Sec. 6.2.7.3")},
        "validity": {"d_p": _r(0.0, 80.0, "um"),
                     "d_mother": _r(180.0, 400.0, "um")},
        "source": "thesis",
        "notes": "cyclone debris: average of the Ch. 4 catch-pot PSDs truncated at 80 um and rescaled; truncate "
                 "further to the largest feed size when that is below d_max (Sec. 6.2.7.3)",
    }
    return [single, jet, bb, cyc, debris_bed, debris_cyc, single_e]


def thesis_kernels(case: str = "simulation", materials: tuple[str, ...] = (F_CLC,)) -> KernelSet:
    """The built-in kernel set of the thesis: F-CLC, the material of the PBM runs (optionally E-CLC too).

    Parameters
    ----------
    case : {"simulation", "validation"}
        Table 6-4 (FB/CFB simulations, default) or Table 6-2 (validation run; differs in C_bb and u_mf).
    materials : tuple of str
        ``("F-CLC",)`` (default) or ``("F-CLC", "E-CLC")`` to add the E-CLC single-particle kernel (Table 3-4);
        the thesis has no full E-CLC set (its jet exponents are flagged unreliable, Ch. 5).

    Returns
    -------
    KernelSet
        Kernels named ``single_particle``, ``jet``, ``bubbling_bed``, ``cyclone``, ``debris_psd_bed``,
        ``debris_psd_cyclone`` (F-CLC) [and ``single_particle:E-CLC``]; read ``ks["jet"].params_si``.
    """
    unknown = set(materials) - {F_CLC, E_CLC}
    if unknown:
        raise ValueError(f"the thesis has kernels for F-CLC (and E-CLC single particle), not {sorted(unknown)}")
    table = "Table 6-4" if case == "simulation" else "Table 6-2"
    entries = [e for e in _entries(case) if e["material"] in materials]
    ks = from_entries(entries,
                      provenance={"source": "thesis", "case": case, "reference": REFERENCE,
                                  "tables": [table, "Table 6-1", "Table 3-3", "Table 3-4", "Table 5-5"],
                                  "raw_files": [], "settings": {}},
                      kernel_provenance={"reference": f"thesis {table}"})
    ks.created = utc_now()
    ks.labreduce_version = __version__
    return ks
