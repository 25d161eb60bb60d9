"""The PBM as units and a solver (issue 16): bit-identical to the code before the split, one definition of each
correlation, named parameter records instead of positional vectors."""
from __future__ import annotations

import importlib.util
import typing

import numpy as np
import pytest

from conftest import ROOT
from labreduce import pbm
from labreduce.pbm import flowsheet, solver
from labreduce.pbm.units import bed, cyclone, deadtime, freeboard, makeup
from labreduce.physics import entrainment, fluidisation, separation

GOLDEN = ROOT / "tests" / "golden" / "pbm_reference_648b334.npz"
_spec = importlib.util.spec_from_file_location("make_pbm_reference",
                                               ROOT / "tests" / "golden" / "make_pbm_reference.py")
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)


@pytest.mark.regression  # golden arrays from the program itself (commit 648b334), not an independent oracle
@pytest.mark.parametrize("key", sorted(reference.RUNS))
def test_bit_identical_to_the_code_before_the_split(key):
    """Every saved array equals the pre-split reference (commit 648b334) exactly: np.array_equal, no tolerance."""
    ref = np.load(GOLDEN)
    for name, arr in reference.arrays(key).items():
        assert np.array_equal(arr, ref[f"{key}.{name}"], equal_nan=True), f"{key}: {name} differs"


@pytest.mark.parametrize("args", [(0.005, 55.0, 1.2, 3300.0, 262e-6, 9.81), (0.003, 30.0, 1.18, 3300.0, 2.9e-4, 9.8),
                                  (0.005, 0.0, 1.2, 3300.0, 262e-6, 9.8), (0.005, 3.0, 1.2, 3300.0, 262e-6, 9.8)])
def test_merry_jet_height_compiled_is_the_same_function(args):
    assert fluidisation.merry_jet_height_compiled(*args) == fluidisation.merry_jet_height(*args)


@pytest.mark.parametrize("u_mf,u_sup", [(0.086, 0.243), (0.3, 0.2), (0.01, 5.0)])
def test_bed_height_ratio_compiled_is_the_same_function(u_mf, u_sup):
    assert entrainment.bed_height_ratio_compiled(u_mf, u_sup) == entrainment.bed_height_ratio(u_mf, u_sup)


def test_u_mf_coefficient_form_equals_the_correlation():
    """u_mf = C d^1.8 (the PBM's per-step form) agrees with Eq 5-22 written out; same value to rounding."""
    rho, mu = fluidisation.gas_properties("air")
    c = fluidisation.u_mf_coefficient(3300.0, rho, mu, g=9.8)
    for d in (100e-6, 294.7e-6, 600e-6):
        assert fluidisation.u_mf_from_coefficient(c, d) == pytest.approx(
            fluidisation.u_mf_baeyens_geldart(d, 3300.0, rho, mu, g=9.8), rel=1e-14)


def test_loading_exponent_branches():
    k = separation.loading_exponent
    assert k(1e-6) == 0.81 and k(0.5) == 0.15
    assert 0.15 < k(0.01) < 0.81 and 0.15 < k(0.05) < 0.81
    assert separation.separation_above_limit(0.01, 0.02) == 0.0
    assert separation.separation_above_limit(0.04, 0.01) == pytest.approx(0.75)


@pytest.mark.parametrize("record", [bed.BedParams, freeboard.FreeboardParams, cyclone.CycloneParams,
                                    makeup.MakeupParams, deadtime.DelayLines, solver.Settings, solver.Outputs,
                                    flowsheet.UnitParams])
def test_unit_parameters_are_named_typed_records(record):
    """Each unit's parameters are a NamedTuple with a type per field (no positional parameter vectors)."""
    assert issubclass(record, tuple) and record._fields
    hints = typing.get_type_hints(record)
    assert set(hints) == set(record._fields)


def test_unit_parameters_of_a_segment():
    m = pbm.model.build(pbm.build_case("cfb-3"))
    st = m.segment_setup(m.cfg.schedule[0], m.d32_of(m.x0), 3.2)
    units = flowsheet.unit_parameters(m, st, "thesis", 40, 1.0)
    assert units.bed.u_jet == 55.0 and units.bed.hydro_per_step and not units.bed.exponential
    assert len(units.cyclones) == 1 and units.cyclones[0].eta_inner.shape == (40,)
    assert flowsheet.delay_times(st) == [st.tau_freeboard, st.tau_cyc[0], st.tau_cyc[0], st.tau_rec[0]]
