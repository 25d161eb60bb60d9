"""Attrition inputs of the population balance model as one plain dataclass of SI floats.

The PBM does not depend on the kernel-file machinery: everything it needs from the attrition correlations is
:class:`AttritionKernels`, with the thesis defaults of Table 6-4 (FB/CFB runs) and Table 6-2 (validation run).
:func:`from_kernel_set` converts a :mod:`labreduce.kernels` set (campaign kernels, ``--kernels FILE``) when that
package is available.

Breakability multiplier χ (Tables 6-5/6-6): both αH/K_c² and b_sp are multiplied by it (thesis text), so that
d_min (Eq 6-23) is unchanged; labreduce multiplies the jet and cyclone intercepts b_jet, b_cyc by χ too, so the
transition velocities u_jet,0 and u_cyc,0 are unchanged as well (docs/decisions.md, PBM).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace, asdict

from labreduce.core.errors import InputError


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

    alpha_H_Kc2: float = 2.69e-5
    b_sp: float = 2.32e-5
    c_jet: float = 5.53e-7
    b_jet: float = 1.10e-9
    x_jet: float = 2.0
    y_jet: float = 1.7
    c_bb: float = 1.25e-3
    c_cyc: float = 1.67e-6
    b_cyc: float = 4.95e-5
    exp_u_cyc: float = 3.0
    exp_d_cyc: float = -1.0
    exp_mu_cyc: float = -0.2
    jet_vcrit_a: float = 0.0719
    jet_vcrit_b: float = 0.84
    ea1: float = 1.64
    eb1: float = 49.83
    ea2: float = 3.07
    eb2: float = 4.78
    d_max_debris: float = 80e-6
    c_beta: float = 0.3
    beta_cyc: float = 0.3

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
    if which == "table6-4":
        return AttritionKernels()
    if which == "table6-2":
        return AttritionKernels(c_bb=4.85e-4)
    raise ValueError(f"unknown thesis kernel set '{which}'")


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
    kw: dict = {}
    validity: dict = {}
    items = getattr(ks, "kernels", ks)
    if hasattr(ks, "pick"):
        chosen = []
        for t in dict.fromkeys(k.type for k in items):
            if t == "debris_psd":  # bed and cyclone debris PSDs are two roles of one type: keep both
                for src in ("fit", "thesis", "simulation"):
                    found = ks.select(t, material, src)
                    if found:
                        chosen += found
                        break
            else:
                k = ks.pick(t, material)
                if k is not None:
                    chosen.append(k)
        items = chosen
    for k in items:
        ktype = getattr(k, "type", None) or (k.get("type") if isinstance(k, dict) else None)
        p = getattr(k, "params_si", None)
        if p is None and isinstance(k, dict):
            p = {n: v["value"] for n, v in k.get("parameters", {}).items()}
        val = getattr(k, "validity", None)
        if val is None and isinstance(k, dict):
            val = k.get("validity", {})
        validity[ktype] = val or {}
        if ktype == "single_particle":
            kw.update(alpha_H_Kc2=p.get("alpha_H_Kc2", base.alpha_H_Kc2), b_sp=p.get("b_sp", base.b_sp))
        elif ktype == "jet":
            if "alpha_H_Kc2" in p:
                kw.setdefault("alpha_H_Kc2", p["alpha_H_Kc2"])
            kw.update({n2: p[n1] for n1, n2 in (("c_jet", "c_jet"), ("b_jet", "b_jet"), ("x", "x_jet"),
                                                ("y", "y_jet")) if n1 in p})
        elif ktype == "bubbling_bed":
            if "c_bb" in p:
                kw["c_bb"] = p["c_bb"]
            elif "R_bb" in p and "u_sup_ref" in p and "u_mf_ref" in p:
                # a measured rate: c_bb = R_bb / (alpha_H_Kc2 (u_sup_ref - u_mf_ref)), Eq 6-54
                a = p.get("alpha_H_Kc2", kw.get("alpha_H_Kc2", base.alpha_H_Kc2))
                kw["c_bb"] = p["R_bb"] / (a * (p["u_sup_ref"] - p["u_mf_ref"]))
            if "alpha_H_Kc2" in p:
                kw.setdefault("alpha_H_Kc2", p["alpha_H_Kc2"])
        elif ktype == "cyclone":
            kw.update({n2: p[n1] for n1, n2 in (("c_cyc", "c_cyc"), ("b_cyc", "b_cyc"), ("exp_u", "exp_u_cyc"),
                                                ("exp_d", "exp_d_cyc"), ("exp_mu", "exp_mu_cyc")) if n1 in p})
        elif ktype == "debris_psd":
            for n1, n2 in (("e_a1", "ea1"), ("e_b1", "eb1"), ("e_a2", "ea2"), ("e_b2", "eb2"),
                           ("d_max", "d_max_debris"), ("c_beta", "c_beta")):
                if n1 in p:
                    kw[n2] = p[n1]
            if "beta" in p:  # a fixed mixture weight is the cyclone debris PSD (section 6.2.7.3)
                kw["beta_cyc"] = p["beta"]
    return replace(base, **{k: float(v) for k, v in kw.items()}), validity
