"""Kernel files: round trips (export -> load -> evaluate, units) and every refusal case, naming the field."""
from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from labreduce import kernels as K
from labreduce.core.errors import InputError
from labreduce.fits.linear import fit_line
from labreduce.campaign.kernels import kernels_from_results
from labreduce.core.result import ReductionResult



def _rng(seed):
    """A generator per fixture, so the data do not depend on the order tests run in (xdist)."""
    return np.random.default_rng(seed)


class FakeResult(ReductionResult):
    """Stands in for a reduction: returns the kernel entries it was given."""

    def __init__(self, kind, entries, files=()):
        super().__init__(kind=kind, files=list(files), settings={"r_definition": "R", "level": 0.95})
        self._entries = entries

    def to_json(self):
        return {}

    def kernels(self):
        return copy.deepcopy(self._entries)


class FakeKind:
    def __init__(self, name):
        self.name = name


def _cov_entry(names, cov):
    return {"names": list(names), "matrix": np.asarray(cov, float).tolist()}


def single_particle_fit_entry():
    """Fit R against X = rho d v^2 for data generated from a known line (Eq 3-14), as the impact reduction does."""
    rho, alpha, b = 3300.0, 2.69e-5, 2.32e-5
    d = np.repeat([377.5e-6, 326.6e-6, 264.6e-6, 230.2e-6, 195.3e-6], 5)
    v = np.tile([2.0, 8.0, 14.0, 20.0, 26.0], 5)
    X = rho * d * v ** 2
    R = alpha * X - b + _rng(1).normal(0, 2e-6, X.size)
    fit = fit_line(X, R)
    cov = np.asarray(fit.covariance)  # order (intercept, slope)
    # (alpha, b_sp) = (slope, -intercept)
    c = np.array([[cov[1, 1], -cov[1, 0]], [-cov[0, 1], cov[0, 0]]])
    entry = {"type": "single_particle", "material": "F-CLC", "equation": "Eq 3-14",
             "parameters": {"alpha_H_Kc2": {"value": fit.slope, "unit": "m^2/J", "stderr": fit.slope_se},
                            "b_sp": {"value": -fit.intercept, "unit": "dimensionless",
                                     "stderr": fit.intercept_se},
                            "rho_p": {"value": rho, "unit": "kg/m^3"}},
             "covariance": _cov_entry(["alpha_H_Kc2", "b_sp"], c),
             "validity": {"v": {"min": 2, "max": 26, "unit": "m/s"}, "d_p": {"min": 180, "max": 400, "unit": "um"}},
             "source": "fit", "notes": "synthetic"}
    return entry, fit, d, v, X


def jet_fit_entry():
    """Unification line R_jet = c_jet X - b_jet fitted to rates generated from Table 6-4 (Ch. 5 step 9)."""
    alpha, rho, x, y = 2.69e-5, 3300.0, 2.0, 1.7
    u = np.array([30, 42.5, 48.75, 55, 55, 55.0])
    dor = np.array([5, 5, 5, 3, 4, 5.0]) * 1e-3
    X = alpha * rho * u ** x * dor ** y
    R = 5.53e-7 * X - 1.10e-9 + _rng(2).normal(0, 2e-10, X.size)
    fit = fit_line(X, R)
    cov = np.asarray(fit.covariance)
    c = np.array([[cov[1, 1], -cov[1, 0]], [-cov[0, 1], cov[0, 0]]])
    entry = {"type": "jet", "material": "F-CLC", "equation": "Eq 5-25",
             "parameters": {"alpha_H_Kc2": {"value": alpha, "unit": "m^2/J"},
                            "c_jet": {"value": fit.slope, "unit": "m^-0.7/s", "stderr": fit.slope_se},
                            "b_jet": {"value": -fit.intercept, "unit": "1/s", "stderr": fit.intercept_se},
                            "x": {"value": x, "unit": "dimensionless"}, "y": {"value": y, "unit": ""},
                            "rho_p": {"value": rho, "unit": "kg/m^3"}},
             "covariance": _cov_entry(["c_jet", "b_jet"], c),
             "validity": {"u_jet": {"min": 30, "max": 55, "unit": "m/s"}, "d_or": {"min": 3, "max": 5, "unit": "mm"}},
             "source": "fit"}
    return entry, fit, u, dor, X


def cyclone_fit_entry():
    alpha = 2.69e-5
    u = np.repeat([12.0, 16, 20, 24], 3)
    d = np.tile([377.5e-6, 277.0e-6, 195.3e-6], 4)
    mu = np.full(u.size, 0.1)
    X = alpha * u ** 3 / (d * mu ** 0.2)
    R = 1.67e-6 * X - 4.95e-5 + _rng(3).normal(0, 1e-4, X.size)
    fit = fit_line(X, R)
    entry = {"type": "cyclone", "material": "F-CLC", "equation": "Eq 4-3",
             "parameters": {"alpha_H_Kc2": {"value": alpha, "unit": "m^2/J"},
                            "c_cyc": {"value": fit.slope, "unit": "kg*s/m^2"},
                            "b_cyc": {"value": -fit.intercept, "unit": "dimensionless"},
                            "exp_u": {"value": 3, "unit": ""}, "exp_d": {"value": -1, "unit": ""},
                            "exp_mu": {"value": -0.2, "unit": ""}},
             "validity": {"u_cyc_in": {"min": 12, "max": 24, "unit": "m/s"}}, "source": "fit"}
    return entry, fit, u, d, mu, X


# ------------------------------------------------------------------------------------------- round trips

def test_export_load_evaluate_reproduces_the_fits(tmp_path):
    sp, sp_fit, d, v, X = single_particle_fit_entry()
    jet, jet_fit, u, dor, Xj = jet_fit_entry()
    cyc, cyc_fit, uc, dc, mu, Xc = cyclone_fit_entry()
    raw = tmp_path / "impact.csv"
    raw.write_text("run_id\n1\n")
    results = [(FakeKind("impact"), FakeResult("impact", [sp], files=[raw])),
               (FakeKind("jet"), FakeResult("jet", [jet])), (FakeKind("cyclone"), FakeResult("cyclone", [cyc]))]
    ks = kernels_from_results(results, campaign=tmp_path)
    path = K.dump(ks, tmp_path / "out" / "kernels.json")
    back = K.load(path)
    assert back.names == ["single_particle:F-CLC", "jet:F-CLC", "cyclone:F-CLC"]

    got = K.evaluate(back.find("single_particle"), d_p=d, v=v, clip=False)
    np.testing.assert_allclose(got, sp_fit.predict(X), rtol=1e-12, atol=0)
    got = K.evaluate(back.find("jet"), u_jet=u, d_or=dor, clip=False)
    np.testing.assert_allclose(got, jet_fit.predict(Xj), rtol=1e-12, atol=0)
    got = K.evaluate(back.find("cyclone"), u_cyc_in=uc, d_p=dc, mu=mu, clip=False)
    np.testing.assert_allclose(got, cyc_fit.predict(Xc), rtol=1e-12, atol=0)

    # the transition velocity is where the fitted line crosses zero (Eq 3-14): R(v_p0) = 0
    k = back.find("single_particle")
    v0 = K.threshold(k, d_p=300e-6)
    with pytest.warns(K.KernelValidityWarning, match="v from"):  # v0 ~ 0.9 m/s is below the 2 m/s tested
        assert abs(K.evaluate(k, d_p=300e-6, v=v0, clip=False)) < 1e-15
    # covariance survives with its sign structure: var(b_sp) = var(intercept)
    se = back.find("single_particle").standard_errors()  # from the given stderr, or the covariance diagonal
    assert se["b_sp"] == pytest.approx(sp_fit.intercept_se, rel=1e-12)
    assert K.thesis_kernels()["jet"].standard_errors()["c_jet"] is None
    names, cov = back.find("single_particle").covariance_si
    assert names == ["alpha_H_Kc2", "b_sp"]
    assert cov[1, 1] == pytest.approx(sp_fit.intercept_se ** 2, rel=1e-12)
    assert cov[0, 1] == pytest.approx(-np.asarray(sp_fit.covariance)[0, 1], rel=1e-12)

    # provenance: raw file with its SHA-256, settings, version
    prov = back.find("single_particle").provenance
    assert prov["experiment"] == "impact"
    assert prov["raw_files"][0]["sha256"] == __import__("hashlib").sha256(raw.read_bytes()).hexdigest()
    assert prov["settings"]["r_definition"] == "R"
    assert back.provenance["campaign"] == str(tmp_path)
    assert back.labreduce_version


def test_kernel_files_are_reproducible_without_a_clock(tmp_path, monkeypatch):
    """No wall-clock time in a kernel file unless SOURCE_DATE_EPOCH asks for one: two exports are identical."""
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    from labreduce.kernels.thesis import thesis_kernels

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    K.dump(thesis_kernels(), a)
    K.dump(thesis_kernels(), b)
    assert a.read_bytes() == b.read_bytes()
    assert K.load(a).created is None
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert thesis_kernels().created == "2023-11-14T22:13:20Z"


def test_units_round_trip_um_and_g(tmp_path):
    """A file written in µm and g loads to the same SI values (parameters, stderr, covariance, validity)."""
    ks = K.thesis_kernels()
    sp = ks["single_particle"]
    d = ks["debris_psd_bed"]
    sp_g = sp.with_units({"rho_p": "g/cm^3", "alpha_H_Kc2": "cm^2/(g*cm^2/s^2)"})
    d_um = d.with_units({"d_max": "µm"})
    cyc, _, *_ = cyclone_fit_entry()
    cyc["parameters"]["c_cyc"]["stderr"] = 1e-8
    cyc["covariance"] = {"names": ["c_cyc", "b_cyc"], "matrix": [[1e-16, -2e-13], [-2e-13, 1e-9]]}
    k_si = K.Kernel.from_dict(cyc)
    k_g = k_si.with_units({"c_cyc": "g*s/mm^2"})
    assert k_g.parameters["c_cyc"].value == pytest.approx(1.67e-6 * 1e3 / 1e6, rel=0.2)
    out = K.KernelSet([sp_g, d_um, k_g])
    text_path = K.dump(out, tmp_path / "k.json")
    doc = json.loads(text_path.read_text())
    assert doc["kernels"][0]["parameters"]["rho_p"]["unit"] == "g/cm^3"
    assert doc["kernels"][0]["parameters"]["rho_p"]["value"] == pytest.approx(3.3)
    assert doc["kernels"][1]["parameters"]["d_max"] == {"value": pytest.approx(80.0), "unit": "µm",
                                                        "source": "Table 6-1; Sec. 6.2.5.3"}
    back = K.load(text_path)
    for orig, new in ((sp, back[sp.name]), (d, back[d.name]), (k_si, back[k_si.name])):
        for n, v in orig.params_si.items():
            assert new.params_si[n] == pytest.approx(v, rel=1e-12, abs=0), n
    assert back[k_si.name].stderr_si["c_cyc"] == pytest.approx(1e-8, rel=1e-12)
    np.testing.assert_allclose(back[k_si.name].covariance_si[1], k_si.covariance_si[1], rtol=1e-12)
    # hand-written file in µm and g/cm^3
    entry = {"type": "single_particle", "material": "X", "equation": "Eq 3-14", "source": "fit",
             "parameters": {"alpha_H_Kc2": {"value": 2.69e-5, "unit": "m^2/J"},
                            "b_sp": {"value": 2.32e-5, "unit": "dimensionless"},
                            "rho_p": {"value": 3.3, "unit": "g/cm^3"}},
             "validity": {"d_p": {"min": 180, "max": 400, "unit": "um"}}}
    k = K.Kernel.from_dict(entry)
    assert k.params_si["rho_p"] == pytest.approx(3300.0, rel=1e-12)
    assert k.validity_si["d_p"] == pytest.approx((180e-6, 400e-6), rel=1e-12)
    assert k.quantities["rho_p"].to("kg/m^3").magnitude == pytest.approx(3300.0)


def test_dump_is_atomic_and_validates(tmp_path):
    ks = K.thesis_kernels()
    bad = copy.deepcopy(ks)
    bad.kernels[1].parameters["x"].unit = "m/s"
    dest = tmp_path / "k.json"
    with pytest.raises(InputError) as e:
        K.dump(bad, dest)
    assert e.value.field == "kernels[1].parameters.x.unit"
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary left
    K.dump(ks, dest)
    assert K.load(dest).names == ks.names


# ---------------------------------------------------------------------------------------------- refusals

def _doc():
    return K.thesis_kernels().to_dict()


def _refused(doc, tmp_path, field, words=()):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError) as e:
        K.load(p)
    assert e.value.field == field, str(e.value)
    assert e.value.file == str(p)
    for w in words:
        assert w in str(e.value)
    return e.value


def test_refuses_missing_parameter(tmp_path):
    doc = _doc()
    del doc["kernels"][1]["parameters"]["c_jet"]
    _refused(doc, tmp_path, "kernels[1].parameters.c_jet", ["missing parameter 'c_jet'"])


def test_refuses_missing_value_and_unit(tmp_path):
    doc = _doc()
    del doc["kernels"][0]["parameters"]["b_sp"]["unit"]
    _refused(doc, tmp_path, "kernels[0].parameters.b_sp.unit", ["missing unit"])
    doc = _doc()
    doc["kernels"][1]["parameters"]["x"]["unit"] = None  # null is not "dimensionless"
    _refused(doc, tmp_path, "kernels[1].parameters.x.unit", ["missing unit"])
    doc = _doc()
    doc["kernels"][0]["parameters"]["b_sp"]["value"] = None
    _refused(doc, tmp_path, "kernels[0].parameters.b_sp.value", ["missing value"])
    doc = _doc()
    doc["kernels"][0]["parameters"]["b_sp"]["value"] = "2.3e-5"
    _refused(doc, tmp_path, "kernels[0].parameters.b_sp.value", ["number"])


def test_refuses_unknown_unit(tmp_path):
    doc = _doc()
    doc["kernels"][3]["parameters"]["c_cyc"]["unit"] = "kg*s/furlongz^2"
    _refused(doc, tmp_path, "kernels[3].parameters.c_cyc.unit", ["unknown unit"])


def test_refuses_exponent_with_a_unit(tmp_path):
    doc = _doc()
    doc["kernels"][1]["parameters"]["x"]["unit"] = "m/s"
    _refused(doc, tmp_path, "kernels[1].parameters.x.unit", ["wrong dimension", "dimensionless"])


def test_refuses_length_in_kg(tmp_path):
    doc = _doc()
    doc["kernels"][4]["parameters"]["d_max"]["unit"] = "kg"
    _refused(doc, tmp_path, "kernels[4].parameters.d_max.unit", ["wrong dimension"])


def test_refuses_schema_version_from_the_future(tmp_path):
    doc = _doc()
    doc["schema_version"] = K.SCHEMA_VERSION + 1
    _refused(doc, tmp_path, "schema_version", ["from the future"])


def test_c_jet_dimension_follows_the_fitted_exponents(tmp_path):
    """c_jet is s^(x-3) m^(3-x-y): E-CLC's x = 6, y = 3.6 needs s^3 m^-6.6 (ch5 spec), not m^-0.7/s."""
    doc = _doc()
    j = doc["kernels"][1]["parameters"]
    j["x"]["value"], j["y"]["value"] = 6.0, 3.6
    _refused(doc, tmp_path, "kernels[1].parameters.c_jet.unit", ["wrong dimension"])
    j["c_jet"] = {"value": 1.41e-9, "unit": "s^3/m^6.6"}
    ks = K.from_dict(doc)
    assert ks["jet"].params_si["c_jet"] == pytest.approx(1.41e-9)


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.update(format="something-else"), "format"),
    (lambda d: d.pop("schema_version"), "schema_version"),
    (lambda d: d.update(schema_version="1"), "schema_version"),
    (lambda d: d.pop("kernels"), "kernels"),
    (lambda d: d["kernels"][0].update(type="fragmentation"), "kernels[0].type"),
    (lambda d: d["kernels"][0].update(source="guess"), "kernels[0].source"),
    (lambda d: d["kernels"][0].pop("material"), "kernels[0].material"),
    (lambda d: d["kernels"][0].pop("equation"), "kernels[0].equation"),
    (lambda d: d["kernels"][1].update(name="single_particle"), "kernels[1].name"),
    (lambda d: d["kernels"][0]["parameters"]["rho_p"].update(value=-3300), "kernels[0].parameters.rho_p.value"),
    (lambda d: d["kernels"][0]["parameters"]["b_sp"].update(stderr=-1.0), "kernels[0].parameters.b_sp.stderr"),
    (lambda d: d["kernels"][5]["parameters"]["beta"].update(value=1.3), "kernels[5].parameters.beta.value"),
    (lambda d: d["kernels"][0]["validity"]["v_p"].update(min=30), "kernels[0].validity.v_p"),
    (lambda d: d["kernels"][0]["validity"]["v_p"].update(unit="kg"), "kernels[0].validity.v_p.unit"),
    (lambda d: d["kernels"][0]["validity"]["v_p"].update(unit="m/sekund"), "kernels[0].validity.v_p.unit"),
    (lambda d: d["kernels"][0].update(covariance={"names": ["alpha_H_Kc2", "c_jet"], "matrix": [[1, 0], [0, 1]]}),
     "kernels[0].covariance.names"),
    (lambda d: d["kernels"][0].update(covariance={"names": ["alpha_H_Kc2", "b_sp"], "matrix": [[1, 0.5]]}),
     "kernels[0].covariance.matrix"),
    (lambda d: d["kernels"][0].update(covariance={"names": ["alpha_H_Kc2", "b_sp"],
                                                  "matrix": [[1, 0.5], [0.2, 1]]}), "kernels[0].covariance.matrix"),
    (lambda d: d["kernels"][0].update(covariance={"names": ["alpha_H_Kc2", "b_sp"],
                                                  "matrix": [[1, 2], [2, 1]]}), "kernels[0].covariance.matrix"),
    (lambda d: d["provenance"].update(raw_files=[{"path": "a.csv", "sha256": "xyz"}]),
     "provenance.raw_files[0].sha256"),
])
def test_refusals_name_the_field(tmp_path, mutate, field):
    doc = _doc()
    mutate(doc)
    _refused(doc, tmp_path, field)


def test_not_json_and_missing_file(tmp_path):
    p = tmp_path / "k.json"
    p.write_text('{"format": "labreduce-kernels",\n "kernels": [')
    with pytest.raises(InputError) as e:
        K.load(p)
    assert e.value.row == 2 and "JSON" in e.value.message
    with pytest.raises(InputError, match="not found"):
        K.load(tmp_path / "none.json")


def test_bubbling_bed_alternative_parameter_groups():
    base = {"type": "bubbling_bed", "material": "F-CLC", "equation": "Eq 6-54", "source": "fit"}
    k = K.Kernel.from_dict({**base, "parameters": {"R_bb": {"value": 2.9e-9, "unit": "1/s"},
                                                   "u_sup_ref": {"value": 0.243, "unit": "m/s"},
                                                   "u_mf_ref": {"value": 2.0, "unit": "cm/s"}}})
    # the measured point is reproduced, and the law is linear in the excess velocity (Eq 6-54)
    assert K.evaluate(k, u_sup=0.243, u_mf=0.020) == pytest.approx(2.9e-9, rel=1e-12)
    assert K.evaluate(k, u_sup=0.466, u_mf=0.020) == pytest.approx(5.8e-9, rel=1e-12)
    with pytest.raises(InputError) as e:
        K.Kernel.from_dict({**base, "parameters": {"R_bb": {"value": 2.9e-9, "unit": "1/s"}}})
    assert e.value.field.startswith("kernel.parameters.u_")


def test_check_reports_all_problems_and_warnings():
    doc = _doc()
    doc["kernels"][1]["parameters"]["x"]["unit"] = "m/s"
    doc["kernels"][3]["parameters"]["c_cyc"]["unit"] = "bogus"
    doc["kernels"][0]["parameters"]["colour"] = {"value": 1, "unit": ""}
    doc["kernels"][0]["validity"]["humidity"] = {"min": 0, "max": 50, "unit": "percent"}
    probs = K.check(doc)
    errs = {p.field for p in probs if p.level == "error"}
    warns = {p.field for p in probs if p.level == "warning"}
    assert errs == {"kernels[1].parameters.x.unit", "kernels[3].parameters.c_cyc.unit"}
    assert warns == {"kernels[0].parameters.colour", "kernels[0].validity.humidity"}
    assert K.check(_doc()) == []


def test_pick_prefers_fits_then_thesis_then_simulation():
    sp, *_ = single_particle_fit_entry()
    cyc, *_ = cyclone_fit_entry()
    sim = copy.deepcopy(cyc)
    sim.update(source="simulation", name="cyclone_cfd_dem")
    th = K.thesis_kernels()
    ks = K.KernelSet([K.Kernel.from_dict(sim), th["cyclone"], K.Kernel.from_dict(cyc), K.Kernel.from_dict(sp)])
    assert ks.pick("cyclone").source == "fit"
    assert ks.pick("cyclone", prefer=("simulation",)).name == "cyclone_cfd_dem"
    assert ks.pick("cyclone", material="E-CLC") is None
    assert ks.pick("jet") is None
    with pytest.raises(InputError, match="several"):
        ks.find("cyclone")
    two = K.KernelSet([K.Kernel.from_dict(cyc), K.Kernel.from_dict({**cyc, "name": "other"})])
    with pytest.raises(InputError, match="several cyclone kernels from 'fit'"):
        two.pick("cyclone")


def test_propagated_uncertainty_equals_the_fit_band(tmp_path):
    """σ of the kernel from its covariance = standard error of the fitted mean line at the same X (delta method
    is exact for a straight line), through a file written in other units."""
    from scipy import stats

    jet, fit, u, dor, X = jet_fit_entry()
    k = K.Kernel.from_dict(jet).with_units({"c_jet": "mm^-0.7/s", "b_jet": "1/h"})
    back = K.load(K.dump(K.KernelSet([k]), tmp_path / "k.json"))[k.name]
    value, se = K.uncertainty(back, u_jet=u, d_or=dor)
    np.testing.assert_allclose(value, fit.predict(X), rtol=1e-10)
    lo, hi = fit.predict_band(X, level=0.95)
    t = stats.t.ppf(0.975, fit.dof)
    np.testing.assert_allclose(se, (hi - lo) / (2 * t), rtol=1e-6)
    # independent stderr only: var = X^2 se_c^2 + se_b^2
    no_cov = K.Kernel.from_dict({**jet, "covariance": None})
    _, se2 = K.uncertainty(no_cov, u_jet=u, d_or=dor)
    np.testing.assert_allclose(se2, np.sqrt((X * fit.slope_se) ** 2 + fit.intercept_se ** 2), rtol=1e-6)
    _, se3 = K.uncertainty(K.thesis_kernels()["jet"], u_jet=55.0, d_or=0.005)
    assert math.isnan(se3)  # the thesis publishes no uncertainty
