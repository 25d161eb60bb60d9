"""The kernel types, each declared once: parameters with units, equation, evaluator, PBM binding.

``TYPES`` is the registry behind the file checks (:mod:`labreduce.kernels.check`), the evaluation
(:func:`labreduce.kernels.evaluate.evaluate`), the PBM's constants (:func:`labreduce.pbm.kernels.from_kernel_set`),
the command line (``labreduce kernels eval``), the JSON schema's type list and ``docs/kernels.md``.

A new kernel type: write its equation as a pure function in :mod:`labreduce.kernels.evaluate` (or call the one in
:mod:`labreduce.physics`) and add its :class:`~labreduce.kernels.spec.KernelType` record here.
"""
from __future__ import annotations

from typing import Mapping

from labreduce.kernels.evaluate import (bubbling_bed_rate, cyclone_extent, cyclone_u0, debris_psd_density, jet_rate,
                                        jet_u0, single_particle_extent, single_particle_v0)
from labreduce.kernels.spec import (ANGLE, BREAKABILITY, C_BB, DENSITY, DIMLESS, LENGTH, NON_NEGATIVE_SHAPE,
                                    PER_SECOND, POSITIVE, SOURCES, TEMPERATURE, VELOCITY, WEIGHT, Bound, InputSpec,
                                    KernelType, ParamSpec, PBMBinding, c_cyc_dimension, c_jet_dimension)

__all__ = ["TYPES", "SOURCES", "KernelType", "canonical_input"]


def _exponent(name: str, meaning: str, bound: Bound | None = None) -> ParamSpec:
    return ParamSpec(name, DIMLESS, f"{meaning} [-]", bound=bound)


def _shape(name: str, meaning: str) -> ParamSpec:
    return ParamSpec(name, DIMLESS, f"{meaning} [-]", bound=NON_NEGATIVE_SHAPE)


def _bubbling_bed_from_rate(p: Mapping[str, float], constants: Mapping[str, float]) -> dict:
    """c_bb = R_bb / (αH/K_c² (u_sup,ref − u_mf,ref)) from a measured steady rate (Eq 6-54 solved for c_bb)."""
    if "c_bb" in p or not all(n in p for n in ("R_bb", "u_sup_ref", "u_mf_ref")):
        return {}
    a = p.get("alpha_H_Kc2", constants["alpha_H_Kc2"])
    return {"c_bb": p["R_bb"] / (a * (p["u_sup_ref"] - p["u_mf_ref"]))}


_ALPHA = ParamSpec("alpha_H_Kc2", BREAKABILITY, "breakability index αH/K_c² [m²/J]", bound=POSITIVE)
_RHO = ParamSpec("rho_p", DENSITY, "particle envelope density [kg/m³]", bound=POSITIVE)
_COMMON_VALIDITY = {"T": TEMPERATURE}

SINGLE_PARTICLE = KernelType(
    name="single_particle", equation="Eq 3-14 / 4-46",
    params=(_ALPHA, ParamSpec("b_sp", DIMLESS, "magnitude of the negative R-axis intercept [-]"), _RHO),
    required=(("alpha_H_Kc2", "b_sp"),),
    inputs=(InputSpec("d_p", LENGTH, "particle size [m]"),
            InputSpec("v_p", VELOCITY, "impact velocity [m/s]"),
            InputSpec("rho_p", DENSITY, "particle density [kg/m³]"),
            InputSpec("theta", ANGLE, "impact angle to the target plane [rad]", default=1.5707963267948966)),
    output="R", output_unit="dimensionless", evaluator=single_particle_extent,
    threshold=single_particle_v0, intercept="b_sp", velocity_inputs=("v_p", "v", "velocity"),
    aliases={"v": "v_p", "velocity": "v_p"}, extra_validity=_COMMON_VALIDITY,
    pbm=PBMBinding(fields=(("alpha_H_Kc2", "alpha_H_Kc2"), ("b_sp", "b_sp"))))

JET = KernelType(
    name="jet", equation="Eq 5-25 / 6-43",
    params=(_ALPHA,
            ParamSpec("c_jet", c_jet_dimension, "jet attrition index [s^(x-3) m^(3-x-y)]", ("x", "y")),
            ParamSpec("b_jet", PER_SECOND, "jet attrition constant term [1/s]"),
            _exponent("x", "jet velocity exponent", Bound(lambda v: v > 0, "jet velocity exponent must be positive")),
            _exponent("y", "orifice size exponent"),
            _RHO,
            ParamSpec("u_jet0", VELOCITY, "reported jet transition velocity [m/s] at d_or_ref", bound=POSITIVE),
            ParamSpec("d_or_ref", LENGTH, "orifice size u_jet0 refers to [m]", bound=POSITIVE)),
    required=(("alpha_H_Kc2", "c_jet", "b_jet", "x", "y"),),
    inputs=(InputSpec("u_jet", VELOCITY, "jet (orifice) gas velocity [m/s]"),
            InputSpec("d_or", LENGTH, "orifice diameter [m]"),
            InputSpec("n_or", DIMLESS, "number of orifices [-]", default=1.0),
            InputSpec("rho_p", DENSITY, "particle density [kg/m³]")),
    output="R_jet", output_unit="1/s", evaluator=jet_rate,
    threshold=jet_u0, intercept="b_jet", velocity_inputs=("u_jet", "u_or"),
    aliases={"u_or": "u_jet"}, extra_validity=_COMMON_VALIDITY,
    pbm=PBMBinding(fields=(("c_jet", "c_jet"), ("b_jet", "b_jet"), ("x", "x_jet"), ("y", "y_jet")),
                   fallback=(("alpha_H_Kc2", "alpha_H_Kc2"),)))

BUBBLING_BED = KernelType(
    name="bubbling_bed", equation="Eq 6-54",
    params=(_ALPHA,
            ParamSpec("c_bb", C_BB, "bubbling-bed attrition index [kg m⁻¹ s⁻²]"),
            ParamSpec("R_bb", PER_SECOND, "measured steady bubbling-bed rate [1/s]"),
            ParamSpec("u_sup_ref", VELOCITY, "superficial velocity at which R_bb was measured [m/s]"),
            ParamSpec("u_mf_ref", VELOCITY, "minimum fluidisation velocity at which R_bb was measured [m/s]"),
            ParamSpec("u_mf", VELOCITY, "default minimum fluidisation velocity [m/s]")),
    required=(("alpha_H_Kc2", "c_bb"), ("R_bb", "u_sup_ref", "u_mf_ref")),
    inputs=(InputSpec("u_sup", VELOCITY, "superficial gas velocity [m/s]"),
            InputSpec("u_mf", VELOCITY, "minimum fluidisation velocity [m/s]")),
    output="R_bb", output_unit="1/s", evaluator=bubbling_bed_rate, extra_validity=_COMMON_VALIDITY,
    pbm=PBMBinding(fields=(("c_bb", "c_bb"),), derive=_bubbling_bed_from_rate,
                   fallback=(("alpha_H_Kc2", "alpha_H_Kc2"),)))

CYCLONE = KernelType(
    name="cyclone", equation="Eq 4-3 / 6-69",
    params=(_ALPHA,
            ParamSpec("c_cyc", c_cyc_dimension, "cyclone attrition index [kg s^(a-2) m^(-a-b)]", ("exp_u", "exp_d")),
            ParamSpec("b_cyc", DIMLESS, "cyclone attrition constant term [-] (extent per pass)"),
            _exponent("exp_u", "gas inlet velocity exponent",
                      Bound(lambda v: v > 0, "velocity exponent must be positive")),
            _exponent("exp_d", "particle size exponent"),
            _exponent("exp_mu", "solids loading exponent")),
    required=(("alpha_H_Kc2", "c_cyc", "b_cyc", "exp_u", "exp_d", "exp_mu"),),
    inputs=(InputSpec("u_cyc_in", VELOCITY, "cyclone inlet gas velocity [m/s]"),
            InputSpec("d_p", LENGTH, "particle size [m]"),
            InputSpec("mu", DIMLESS, "solids loading, kg solids per kg gas [-]")),
    output="R_cyc", output_unit="dimensionless", evaluator=cyclone_extent,
    threshold=cyclone_u0, intercept="b_cyc", velocity_inputs=("u_cyc_in", "u_gas", "u_cyc"),
    aliases={"u_gas": "u_cyc_in", "u_cyc": "u_cyc_in"}, extra_validity=_COMMON_VALIDITY,
    pbm=PBMBinding(fields=(("c_cyc", "c_cyc"), ("b_cyc", "b_cyc"), ("exp_u", "exp_u_cyc"), ("exp_d", "exp_d_cyc"),
                           ("exp_mu", "exp_mu_cyc"))))

DEBRIS_PSD = KernelType(
    name="debris_psd", equation="Eq 6-60 to 6-62",
    params=(_shape("e_a1", "beta 1 right-hand shape parameter e_a"),
            _shape("e_b1", "beta 1 left-hand shape parameter e_b"),
            _shape("e_a2", "beta 2 shape parameter e_a"),
            _shape("e_b2", "beta 2 shape parameter e_b"),
            ParamSpec("d_max", LENGTH, "maximum debris size [m]", bound=POSITIVE),
            ParamSpec("beta", DIMLESS, "weight of beta 1 in the mixture [-]", bound=WEIGHT),
            ParamSpec("c_beta", DIMLESS, "c of Eq 6-62, beta = 1 - c X_jet [-]")),
    required=(("e_a1", "e_b1", "e_a2", "e_b2", "d_max", "beta"), ("e_a1", "e_b1", "e_a2", "e_b2", "d_max", "c_beta")),
    inputs=(InputSpec("d_p", LENGTH, "debris particle size [m]"),
            InputSpec("X_jet", DIMLESS, "mass fraction of the bed in the jet region [-] (with c_beta)")),
    output="x_de", output_unit="1/m", evaluator=debris_psd_density,
    extra_validity={"d_mother": LENGTH, **_COMMON_VALIDITY},
    # a fixed mixture weight is the cyclone debris PSD (section 6.2.7.3); bed and cyclone PSDs are two roles
    pbm=PBMBinding(fields=(("e_a1", "ea1"), ("e_b1", "eb1"), ("e_a2", "ea2"), ("e_b2", "eb2"),
                           ("d_max", "d_max_debris"), ("c_beta", "c_beta"), ("beta", "beta_cyc")), keep_all=True))

TYPES: dict[str, KernelType] = {kt.name: kt for kt in (SINGLE_PARTICLE, JET, BUBBLING_BED, CYCLONE, DEBRIS_PSD)}


def canonical_input(type_name: str, name: str) -> str:
    """The canonical name of an input (or validity quantity) spelled ``name`` for a kernel of ``type_name``."""
    kt = TYPES.get(type_name)
    return name if kt is None else kt.canonical_input(name)
