"""The PBM takes one kernel per type from a campaign file: the lab fit for the material, not whichever came last."""
import pytest

from labreduce.core.errors import InputError


def _campaign_set():
    from labreduce import kinds
    from labreduce.campaign.kernels import kernels_from_results
    from conftest import RAW

    results = [(kinds.get(k), kinds.get(k).reduce(RAW / kinds.get(k).dirname))
               for k in ("impact", "cyclone", "dem")]
    return kernels_from_results(results, campaign=RAW)


def test_lab_cyclone_fit_wins_over_the_cfd_dem_kernel():
    from labreduce.pbm.kernels import from_kernel_set

    ks = _campaign_set()
    assert len(ks.select("cyclone")) >= 2  # lab fit and CFD-DEM kernel both present
    lab = ks.pick("cyclone", "F-CLC")
    assert lab.source == "fit"
    k, _ = from_kernel_set(ks, material="F-CLC")
    assert k.c_cyc == pytest.approx(lab.params_si["c_cyc"], rel=1e-12)
    sp = ks.pick("single_particle", "F-CLC")
    assert k.alpha_H_Kc2 == pytest.approx(sp.params_si["alpha_H_Kc2"], rel=1e-12)


def test_several_materials_must_be_named():
    from labreduce.pbm.kernels import from_kernel_set

    ks = _campaign_set()
    with pytest.raises(InputError, match="several"):
        from_kernel_set(ks)  # F-CLC and E-CLC single-particle fits: which one?


def test_jet_report_carries_the_pbm_validation_section():
    """The example jet campaign has bed PSDs: its report validates its own kernels with the PBM (Eq 6-77)."""
    from conftest import RAW
    from labreduce.kinds.jet import reduce

    r = reduce(RAW / "jet")
    assert RAW / "jet" / "bed_psd" / "final.csv" in r.files  # hashed on the title page
    v = r.pbm_validation()
    e = v.errors
    for k in ("e_d_av_percent", "e_d_saut_percent", "max_abs_dQ3_percent"):
        assert e[k] >= 0
    # Eq 6-77 from the reported diameters
    assert e["e_d_av_percent"] == pytest.approx(abs(e["d_av_exp_um"] - e["d_av_sim_um"]) / e["d_av_exp_um"] * 100)
    # the bundled final PSD is marked SYNTHETIC (model output plus noise): a pipeline check, never a validation
    assert v.synthetic
    titles = [s.title for s in r.report_sections()]
    assert any("SYNTHETIC final PSD (not a validation)" in t for t in titles)
    assert not any("PBM validation" in t for t in titles)
