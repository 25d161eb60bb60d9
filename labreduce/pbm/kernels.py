"""Attrition inputs of the population balance model as one plain dataclass of SI floats.

Everything the PBM needs from the attrition correlations is :class:`AttritionKernels`. Its values come from a
kernel set through each kernel type's PBM binding (:class:`labreduce.kernels.spec.PBMBinding`, declared with the
type in :mod:`labreduce.kernels.types`): :func:`from_kernel_set` for campaign kernels or ``--kernels FILE``, and the
defaults are the thesis set itself (:func:`labreduce.kernels.thesis.thesis_kernels`: Table 6-4 for the FB/CFB
runs, Table 6-2 for the validation run), so the thesis values are written once.

Breakability multiplier χ (Tables 6-5/6-6): both αH/K_c² and b_sp are multiplied by it (thesis text), so that
d_min (Eq 6-23) is unchanged; labreduce multiplies the jet and cyclone intercepts b_jet, b_cyc by χ too, so the
transition velocities u_jet,0 and u_cyc,0 are unchanged as well (docs/decisions.md, PBM).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Mapping

from labreduce.core.errors import InputError
from labreduce.kernels import thesis as thesis_set
from labreduce.kernels.types import TYPES

#: Bentham et al. (2004) critical jet impact velocity v = a u_jet^b (Eq 6-24): not a kernel of the set
BENTHAM_VCRIT = {"jet_vcrit_a": 0.0719, "jet_vcrit_b": 0.84}
THESIS_CASES = {"table6-4": "simulation", "table6-2": "validation"}


def _params_and_validity(k) -> tuple[str | None, dict, dict]:
    """Type, SI parameters and validity of a :class:`~labreduce.kernels.model.Kernel` or a kernel entry dict."""
    ktype = getattr(k, "type", None) or (k.get("type") if isinstance(k, dict) else None)
    p = getattr(k, "params_si", None)
    if p is None and isinstance(k, dict):
        p = {n: v["value"] for n, v in k.get("parameters", {}).items()}
    val = getattr(k, "validity", None)
    if val is None and isinstance(k, dict):
        val = k.get("validity", {})
    return ktype, p, val or {}


def chosen_kernels(ks, material: str | None) -> list:
    """One kernel per type (``KernelSet.pick``), or every kernel of the first source for a type whose kernels are
    several roles (``PBMBinding.keep_all``: bed and cyclone debris PSDs)."""
    chosen = []
    for t in dict.fromkeys(k.type for k in ks.kernels):
        if t in TYPES and TYPES[t].pbm.keep_all:
            for src in ("fit", "thesis", "simulation"):
                found = ks.select(t, material, src)
                if found:
                    chosen += found
                    break
        else:
            k = ks.pick(t, material)
            if k is not None:
                chosen.append(k)
    return chosen


def bound_constants(items, base: Mapping[str, float]) -> tuple[dict, dict]:
    """The PBM constants the kernels ``items`` set (through their types' bindings) and their validity per type."""
    chosen: dict = {}
    validity: dict = {}
    for k in items:
        ktype, p, val = _params_and_validity(k)
        validity[ktype] = val
        if ktype in TYPES:
            TYPES[ktype].pbm.constants(p, chosen, base)
    return chosen, validity


def _thesis_constants(case: str) -> dict:
    ks = thesis_set.thesis_kernels(case)
    return {**BENTHAM_VCRIT, **{n: float(v) for n, v in bound_constants(chosen_kernels(ks, None), {})[0].items()}}


_TABLE_6_4 = _thesis_constants("simulation")


@dataclass(frozen=True)
class AttritionKernels:
    """Kernel constants used by the PBM (SI units throughout).

    Attributes
    ----------
    alpha_H_Kc2 : float
        Single-particle breakability index αH/K_c² [m² J⁻¹] (Table 3-3: 2.69e-5).
    b_sp : float
        Single-particle intercept [-] (2.32e-5; Table 6-2's 2.32e5 is a typo).
    c_jet, b_jet, x_jet, y_jet : float
        Jet attrition index [m^-0.7 s^-1], intercept [s⁻¹], velocity and orifice exponents (Eq 6-43; 5.53e-7,
        1.10e-9, 2, 1.7).
    c_bb : float
        Bubbling-bed attrition index [kg m⁻¹ s⁻²] (Eq 6-54; 1.25e-3 Table 6-4, 4.85e-4 Table 6-2).
    c_cyc, b_cyc : float
        Cyclone attrition index [kg s m⁻²] and intercept [-] (Eq 6-69; 1.67e-6, 4.95e-5).
    exp_u_cyc, exp_d_cyc, exp_mu_cyc : float
        Cyclone exponents of u_cyc,in, d_p and μ (3, −1, −0.2).
    jet_vcrit_a, jet_vcrit_b : float
        Bentham et al. (2004) critical jet impact velocity v = a u_jet^b (Eq 6-24; 0.0719, 0.84).
    ea1, eb1, ea2, eb2 : float
        Beta-function shape constants of the debris PSD (Table 6-1).
    d_max_debris : float
        Maximum debris size [m] (80 µm).
    c_beta : float
        Constant of β = 1 − c X_jet for the jet/bubbling-bed debris (Eq 6-62; 0.3).
    beta_cyc : float
        Weight of beta 1 in the cyclone debris PSD (§6.2.7.3; 0.3).
    """

    alpha_H_Kc2: float = _TABLE_6_4["alpha_H_Kc2"]
    b_sp: float = _TABLE_6_4["b_sp"]
    c_jet: float = _TABLE_6_4["c_jet"]
    b_jet: float = _TABLE_6_4["b_jet"]
    x_jet: float = _TABLE_6_4["x_jet"]
    y_jet: float = _TABLE_6_4["y_jet"]
    c_bb: float = _TABLE_6_4["c_bb"]
    c_cyc: float = _TABLE_6_4["c_cyc"]
    b_cyc: float = _TABLE_6_4["b_cyc"]
    exp_u_cyc: float = _TABLE_6_4["exp_u_cyc"]
    exp_d_cyc: float = _TABLE_6_4["exp_d_cyc"]
    exp_mu_cyc: float = _TABLE_6_4["exp_mu_cyc"]
    jet_vcrit_a: float = _TABLE_6_4["jet_vcrit_a"]
    jet_vcrit_b: float = _TABLE_6_4["jet_vcrit_b"]
    ea1: float = _TABLE_6_4["ea1"]
    eb1: float = _TABLE_6_4["eb1"]
    ea2: float = _TABLE_6_4["ea2"]
    eb2: float = _TABLE_6_4["eb2"]
    d_max_debris: float = _TABLE_6_4["d_max_debris"]
    c_beta: float = _TABLE_6_4["c_beta"]
    beta_cyc: float = _TABLE_6_4["beta_cyc"]

    def scaled(self, breakability: float) -> "AttritionKernels":
        """Kernels of a material χ times as breakable (Tables 6-5/6-6): αH/K_c², b_sp, b_jet, b_cyc × χ."""
        if not breakability > 0:
            raise InputError("breakability multiplier must be positive", field="material.breakability",
                             got=breakability)
        return replace(self, alpha_H_Kc2=self.alpha_H_Kc2 * breakability, b_sp=self.b_sp * breakability,
                       b_jet=self.b_jet * breakability, b_cyc=self.b_cyc * breakability)

    def to_dict(self) -> dict:
        return asdict(self)


def thesis_kernels(which: str = "table6-4") -> AttritionKernels:
    """The thesis kernel constants: ``"table6-4"`` (FB/CFB runs) or ``"table6-2"`` (validation, C_bb 4.85e-4)."""
    if which not in THESIS_CASES:
        raise ValueError(f"unknown thesis kernel set '{which}'")
    return AttritionKernels(**_thesis_constants(THESIS_CASES[which]))


def kernels_from_mapping(base: AttritionKernels, mapping: dict, field_prefix: str = "kernels") -> AttritionKernels:
    """Override fields of ``base`` from a config mapping; unknown names and non-finite values are InputErrors."""
    names = {f.name for f in fields(AttritionKernels)}
    kw = {}
    for k, v in mapping.items():
        if k not in names:
            raise InputError(f"unknown kernel constant '{k}'", field=f"{field_prefix}.{k}",
                             expected="one of " + ", ".join(sorted(names)))
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise InputError("kernel constant must be a number", field=f"{field_prefix}.{k}", got=v) from None
        if not math.isfinite(v):
            raise InputError("kernel constant must be finite", field=f"{field_prefix}.{k}", got=v)
        kw[k] = v
    out = replace(base, **kw)
    for k in ("alpha_H_Kc2", "b_sp", "c_jet", "c_bb", "c_cyc", "d_max_debris"):
        if getattr(out, k) < 0:
            raise InputError("kernel constant must not be negative", field=f"{field_prefix}.{k}",
                             got=getattr(out, k))
    if out.d_max_debris <= 0:
        raise InputError("maximum debris size must be positive", field=f"{field_prefix}.d_max_debris")
    return out


def from_kernel_set(ks, base: AttritionKernels | None = None, strict: bool = False, material: str | None = None):
    """Build :class:`AttritionKernels` from a :mod:`labreduce.kernels` kernel set (``kernels.load(path)``).

    Each kernel type present overrides the corresponding constants of ``base`` (thesis Table 6-4 defaults); types
    absent keep the defaults. One kernel per type is used: for a kernel set, the one ``KernelSet.pick`` chooses
    for ``material`` (lab fits before thesis values before simulations; a campaign with several materials must
    name one). Returns ``(kernels, validity)`` where ``validity`` maps kernel type to its validity ranges (SI-free,
    as in the file) so the caller can check operating conditions.
    """
    base = base or AttritionKernels()
    items = chosen_kernels(ks, material) if hasattr(ks, "pick") else getattr(ks, "kernels", ks)
    kw, validity = bound_constants(items, asdict(base))
    return replace(base, **{k: float(v) for k, v in kw.items()}), validity
