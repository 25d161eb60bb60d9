"""Kernel types are declared once (labreduce/kernels/types.py): the checks, the evaluation, the transition
velocities, the PBM's constants and the shipped JSON schema all read the same records."""
from __future__ import annotations

import json
import math

import pytest

from labreduce import kernels as K
from labreduce.core.errors import InputError
from labreduce.kernels.check import SCHEMA_FILE, schema_document
from labreduce.kernels.types import TYPES
from labreduce.pbm import kernels as pbm_kernels


def test_shipped_schema_is_in_step_with_the_types():
    shipped = json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))
    assert shipped == schema_document(), "run labreduce.kernels.check.write_schema() after changing a kernel type"
    kernel = shipped["$defs"]["kernel"]
    assert kernel["properties"]["type"]["enum"] == list(TYPES)
    assert [p["if"]["properties"]["type"]["const"] for p in kernel["allOf"]] == list(TYPES)


@pytest.mark.parametrize("name", list(TYPES))
def test_every_type_is_complete(name):
    kt = TYPES[name]
    assert kt.name == name and kt.equation.startswith("Eq ")
    assert callable(kt.evaluator)
    required = {n for g in kt.required for n in g}
    assert required <= set(kt.param_names)
    for src, dst in kt.pbm.fields + kt.pbm.fallback:
        assert src in kt.param_names
        assert dst in {f for f in pbm_kernels.AttritionKernels.__dataclass_fields__}
    if kt.threshold is not None:
        assert kt.intercept in kt.param_names and kt.velocity_inputs


def test_thesis_kernels_evaluate_through_their_type():
    ks = K.thesis_kernels()
    for k in ks:
        assert k.kind is TYPES[k.type]
    # Eq 5-25 with Table 6-4 (αH/K_c² c_jet ρ_p u² d_or^1.7 − b_jet), written out: not the program's own output
    assert K.evaluate(ks["jet"], u_jet=55.0, d_or=0.005) == pytest.approx(
        2.69e-5 * 5.53e-7 * 3300.0 * 55.0 ** 2 * 0.005 ** 1.7 - 1.10e-9, rel=1e-12)
    assert K.threshold(ks["cyclone"], d_p=300e-6, mu=0.5) > 0
    with pytest.raises(InputError):
        K.threshold(ks["bubbling_bed"], u_sup=0.2)


def test_pbm_defaults_are_the_thesis_kernel_set():
    """AttritionKernels' defaults come from kernels/thesis.py through the PBM binding (one source of values)."""
    d = pbm_kernels.AttritionKernels()
    p = {k.name: k.params_si for k in K.thesis_kernels()}
    assert d.alpha_H_Kc2 == p["single_particle"]["alpha_H_Kc2"] == 2.69e-5
    assert d.b_sp == p["single_particle"]["b_sp"] == 2.32e-5
    assert (d.c_jet, d.b_jet, d.x_jet, d.y_jet) == (5.53e-7, 1.10e-9, 2.0, 1.7)
    assert d.c_bb == 1.25e-3 and pbm_kernels.thesis_kernels("table6-2").c_bb == 4.85e-4
    assert (d.c_cyc, d.b_cyc, d.exp_u_cyc, d.exp_d_cyc, d.exp_mu_cyc) == (1.67e-6, 4.95e-5, 3.0, -1.0, -0.2)
    assert (d.ea1, d.eb1, d.ea2, d.eb2, d.d_max_debris) == (1.64, 49.83, 3.07, 4.78, 80e-6)
    assert (d.c_beta, d.beta_cyc) == (0.3, 0.3)
    assert (d.jet_vcrit_a, d.jet_vcrit_b) == (0.0719, 0.84)
    k, _ = pbm_kernels.from_kernel_set(K.thesis_kernels())
    assert k == d


def test_bubbling_bed_rate_kernel_binds_to_c_bb():
    """A measured steady rate (R_bb at u_sup_ref, u_mf_ref) gives c_bb = R_bb / (αH/K_c² (u_sup − u_mf))."""
    entry = {"type": "bubbling_bed", "parameters": {"R_bb": {"value": 2.9e-9}, "u_sup_ref": {"value": 0.243},
                                                   "u_mf_ref": {"value": 0.020}}}
    k, validity = pbm_kernels.from_kernel_set([entry])
    assert math.isclose(k.c_bb, 2.9e-9 / (2.69e-5 * (0.243 - 0.020)), rel_tol=1e-15)
    assert validity == {"bubbling_bed": {}}
