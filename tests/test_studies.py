"""labreduce.studies: kernel draws, the Dask engine (retry, determinism across worker counts), prediction bands,
and the bad-input exit codes of ``pbm predict``. Kept small: tiny PBM runs (20 classes, a few 10-minute steps)
on a local cluster of threads."""
from __future__ import annotations

import json
import math
import re
import threading

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from labreduce import kernels as kmod
from labreduce import pbm
from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.pbm.kernels import from_kernel_set
from labreduce.studies import sampling, sweep
from labreduce.studies.engine import dask_client, run_tasks
from labreduce.studies.predict import band, predict

TINY = {"scheme": "fast", "dt_s": 600.0, "n_classes": 20, "t_days": 0.05, "from": "given"}
Z95 = 1.6448536269514722  # standard normal 95 % quantile (scipy.stats.norm.ppf(0.95))


def _kernel_doc(rel_c=0.1, rel_b=0.2, rho=0.5) -> dict:
    """The thesis simulation set with a covariance on the jet kernel's (c_jet, b_jet), in the file's units."""
    doc = kmod.thesis_kernels("simulation").to_dict()
    for k in doc["kernels"]:
        if k["type"] == "jet":
            c, b = k["parameters"]["c_jet"]["value"], k["parameters"]["b_jet"]["value"]
            sc, sb = rel_c * c, rel_b * b
            k["covariance"] = {"names": ["c_jet", "b_jet"], "matrix": [[sc * sc, rho * sc * sb],
                                                                      [rho * sc * sb, sb * sb]]}
    return doc


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2, processes=False) as c:
        yield c


def test_sample_seed_is_the_spawned_child():
    kids = np.random.SeedSequence(7).spawn(5)
    for i in (0, 3, 4):
        a = np.random.default_rng(kids[i]).random(3)
        b = np.random.default_rng(sampling.sample_seed(7, i)).random(3)
        assert np.array_equal(a, b)


def test_draws_follow_the_log_normal_of_the_covariance():
    ks = kmod.from_dict(_kernel_doc(rel_c=0.1, rel_b=0.2, rho=0.5))
    dist = sampling.distribution(ks, "F-CLC", kernel_set="table6-4")
    assert [v.name for v in dist.varied] == ["jet"]
    assert {n for n, _ in dist.fixed} >= {"bubbling_bed", "single_particle"}
    c0, b0 = dist.central.c_jet, dist.central.b_jet
    draws = [dist.draw(i, seed=11) for i in range(1500)]
    lc = np.log([d.c_jet / c0 for d in draws])
    lb = np.log([d.b_jet / b0 for d in draws])
    # delta method: sd of ln c = relative sd of c; correlation kept
    assert abs(np.std(lc) - 0.1) < 0.006 and abs(np.std(lb) - 0.2) < 0.012
    assert abs(np.corrcoef(lc, lb)[0, 1] - 0.5) < 0.06
    assert abs(np.median(lc)) < 0.01  # median of the draws is the fitted value
    assert all(d.b_jet > 0 for d in draws)
    # constants outside the covariance are not touched
    assert {d.c_bb for d in draws} == {dist.central.c_bb} and {d.x_jet for d in draws} == {2.0}


def test_band_coverage_of_a_toy_outcome():
    """Toy outcome = c_jet itself: the 5-95 % band of the draws is c0 exp(-+1.645 sigma) (log-normal quantiles)."""
    ks = kmod.from_dict(_kernel_doc(rel_c=0.15))
    dist = sampling.distribution(ks, "F-CLC")
    c0 = dist.central.c_jet
    b = band([dist.draw(i, seed=2).c_jet for i in range(1500)])
    assert b["p05"] == pytest.approx(c0 * math.exp(-Z95 * 0.15), rel=0.02)
    assert b["p95"] == pytest.approx(c0 * math.exp(Z95 * 0.15), rel=0.02)
    assert b["median"] == pytest.approx(c0, rel=0.01)
    # and the band holds 90 % of fresh draws (another seed)
    fresh = np.array([dist.draw(i, seed=99).c_jet for i in range(1000)])
    inside = np.mean((fresh >= b["p05"]) & (fresh <= b["p95"]))
    assert 0.86 < inside < 0.94


def test_band_percentiles_and_non_finite_values():
    b = band(list(np.arange(101.0)) + [math.nan])
    assert (b["p05"], b["median"], b["p95"], b["n"]) == (5.0, 50.0, 95.0, 101)
    assert band([math.nan])["n"] == 0


def test_central_values_bind_like_from_kernel_set():
    ks = kmod.from_dict(_kernel_doc())
    dist = sampling.distribution(ks, "F-CLC", kernel_set="table6-4")
    k_ref, _ = from_kernel_set(ks, material="F-CLC")
    assert dist.central == k_ref


def test_non_psd_covariance_names_the_kernel(tmp_path):
    doc = _kernel_doc(rho=3.0)
    with pytest.raises(InputError, match="kernel 'jet'"):
        sampling.check_covariances(doc)
    f = tmp_path / "k.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="not positive semi-definite"):
        sampling.load_kernel_file(f)


_CALLS: dict = {}
_LOCK = threading.Lock()


def _flaky(x):
    """Fails on the first call for 1, on every call for 2."""
    with _LOCK:
        _CALLS[x] = _CALLS.get(x, 0) + 1
        n = _CALLS[x]
    if x == 2 or (x == 1 and n == 1):
        raise RuntimeError(f"boom {x} #{n}")
    return x * 10


def test_engine_retries_once_and_reports_failures(client):
    _CALLS.clear()
    er = run_tasks(_flaky, [0, 1, 2, 3], client=client, desc="flaky")
    assert er.results == [0, 10, None, 30]
    assert [r["index"] for r in er.retried] == [1] and "boom 1 #1" in er.retried[0]["error"]
    assert len(er.failures) == 1 and er.failures[0]["index"] == 2
    assert [e.split(": ")[1] for e in er.failures[0]["errors"]] == ["boom 2 #1", "boom 2 #2"]
    assert _CALLS[2] == 2 and _CALLS[0] == 1


def test_predict_same_seed_same_numbers_whatever_the_workers(client):
    raw = pbm.get_case("fb-2")
    dist = sampling.distribution(kmod.from_dict(_kernel_doc(rel_c=0.3)), "F-CLC")
    two = predict(raw, dist, samples=4, seed=5, numerics_=TINY, client=client)
    with dask_client(workers=1, processes=False) as c1:
        one = predict(raw, dist, samples=4, seed=5, numerics_=TINY, client=c1)
    assert two.n_ok == one.n_ok == 4 and not two.failures
    assert [r["index"] for r in two.records] == [0, 1, 2, 3]
    for a, b in zip(one.records, two.records):
        assert a == b
    # the kernel spread reaches the outcomes: the band of mass lost is open
    bm = two.bands()["mass_lost_kg"]
    assert bm["p95"] > bm["p05"] > 0
    j = two.to_json()
    assert j["kernels"]["varied"][0]["kernel"] == "jet" and "bubbling_bed" in [f["kernel"] for f in
                                                                              j["kernels"]["fixed"]]
    q = two.q3_band()
    assert len(q) == 20 and q["Q3_median_percent"].iloc[-1] == pytest.approx(100.0)
    assert np.all(q["Q3_p05_percent"] <= q["Q3_p95_percent"] + 1e-12)
    # more samples: the first four are the same draws
    more = predict(raw, dist, samples=5, seed=5, numerics_=TINY, client=client)
    assert more.records[:4] == two.records


def test_cli_predict_bad_inputs(tmp_path, capsys):
    assert main(["pbm", "predict", "--case", "fb-2", "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(_kernel_doc(rho=3.0)))
    assert main(["pbm", "predict", "--case", "fb-2", "--samples", "2", "--kernels", str(f)]) == 2
    err = capsys.readouterr().err
    assert "kernel 'jet'" in err and "positive semi-definite" in err
    assert main(["pbm", "predict", "--case", "nope", "--samples", "2"]) == 2


def test_cli_predict_without_covariance_runs_fixed_and_says_so(tmp_path, capsys):
    f = tmp_path / "k.json"
    f.write_text(json.dumps(kmod.thesis_kernels("simulation").to_dict()))
    rc = main(["pbm", "predict", "--case", "fb-2", "--samples", "2", "--kernels", str(f), "--scheme", "fast",
               "--dt", "600", "--classes", "20", "--days", "0.05", "--workers", "0", "--json",
               "--out", str(tmp_path / "out")])
    cap = capsys.readouterr()
    assert rc == 0
    doc = json.loads(cap.out)
    fixed = {d["kernel"] for d in doc["kernels"]["fixed"]}
    assert {"jet", "bubbling_bed", "single_particle"} <= fixed and doc["kernels"]["varied"] == []
    assert "jet" in cap.err and "no covariance" in cap.err
    b = doc["bands"]["mass_lost_kg"]
    assert b["p05"] == b["p95"] and doc["succeeded"] == 2
    assert [r["sample"] for r in doc["records"]] == [0, 1] and doc["records"][0]["mass_lost_kg"] == b["median"]
    assert (tmp_path / "out" / "prediction_bands.png").is_file()
    assert (tmp_path / "out" / "prediction.json").is_file()


# ------------------------------------------------------------------------------------------------ sweeps

def _sweep_file(tmp_path, fields: str, base='base_case = "cfb-3"') -> str:
    f = tmp_path / "sweep.toml"
    f.write_text(f'{base}\n[numerics]\nscheme = "fast"\ndt_s = 600.0\nn_classes = 20\nt_days = 0.05\n'
                 f'[fields]\n{fields}\n')
    return str(f)


def test_set_field_paths_and_aliases():
    raw = pbm.get_case("cfb-3")
    assert sweep.set_field(raw, "u_jet", 70.0)["units"][0]["u_jet"] == 70.0
    assert sweep.set_field(raw, "units.cyclone.d_cyc", 0.05)["units"][1]["d_cyc"] == 0.05
    assert sweep.set_field(raw, "units[2].h_rec", 0.7)["units"][2]["h_rec"] == 0.7
    assert sweep.set_field(raw, "chi", 10.0)["material"]["breakability"] == 10.0
    assert sweep.set_field(raw, "inventory", 4.0)["initial_psd"]["mass_kg"] == 4.0
    assert sweep.set_field(raw, "simulation.hydrodynamics", "segment")["simulation"]["hydrodynamics"] == "segment"
    assert raw["units"][0]["u_jet"] == 55.0  # the base is not touched
    for bad in ("units.cyclone.d_cyclone", "material.colour", "nonsense.x", "units.dryer.h", "kernels.c_foo"):
        with pytest.raises(InputError, match=f"sweep field '{re.escape(bad)}' does not exist"):
            sweep.set_field(raw, bad, 1.0)
    with pytest.raises(InputError, match="cannot take the value"):
        sweep.set_field(raw, "material.breakability", -1.0)
    with pytest.raises(InputError, match="schedule"):
        sweep.set_field(pbm.get_case("validation"), "u_jet", 40.0)


def test_sweep_grid_on_dask_tidy_table_and_physics(tmp_path, client):
    spec = sweep.load_sweep(_sweep_file(tmp_path, 'u_jet = [40.0, 70.0]\n"material.breakability" = [1.0, 10.0]'))
    assert spec.points() == [{"u_jet": 40.0, "material.breakability": 1.0}, {"u_jet": 40.0,
                             "material.breakability": 10.0}, {"u_jet": 70.0, "material.breakability": 1.0},
                             {"u_jet": 70.0, "material.breakability": 10.0}]
    res = sweep.run_sweep(spec, client=client)
    w = res.wide()
    assert list(w["status"]) == ["ok"] * 4
    att = w["attrition_total_kg"].to_numpy()
    # attrition rises with the jet velocity and with the breakability (Eq 6-43: both multiply R_jet)
    assert att[2] > att[0] and att[3] > att[1] and att[1] > att[0] and att[3] > att[2]
    t = res.table()
    assert len(t) == 4 * len(sweep.SCALARS) and set(t.columns) >= {"point", "u_jet", "outcome", "value", "unit"}
    res.write(tmp_path / "out", figures=False)
    back = pd.read_csv(tmp_path / "out" / "sweep.csv")
    assert len(back) == len(t) and set(back["outcome"]) == set(sweep.SCALARS)
    figs = res.figures()
    assert set(figs) == {f"sweep_{k}" for k in sweep.SCALARS}
    ax = figs["sweep_attrition_total_kg"].axes[0]
    assert len(ax.lines) == 2 and ax.get_xlabel() == "u_jet"  # one line per breakability
    plt.close("all")


def test_cli_sweep_unknown_field_exit_2(tmp_path, capsys):
    f = _sweep_file(tmp_path, '"units.cyclone.d_cyclone" = [0.04, 0.05]')
    assert main(["pbm", "sweep", "--config", f]) == 2
    assert "units.cyclone.d_cyclone" in capsys.readouterr().err
    f = _sweep_file(tmp_path, 'u_jet = [40.0]', base='base_case = "cfb-3"\nmode = "zip"\nbogus = 1')
    assert main(["pbm", "sweep", "--config", f]) == 2
    assert "bogus" in capsys.readouterr().err


def test_serial_runner_has_the_same_retry_rule():
    _CALLS.clear()
    er = run_tasks(_flaky, [0, 1, 2], workers=0)
    assert er.results == [0, 10, None] and [r["index"] for r in er.retried] == [1]
    assert er.failures[0]["index"] == 2 and len(er.failures[0]["errors"]) == 2


def test_existing_cluster_by_scheduler_address(client):
    er = run_tasks(_double, [1, 2, 3], scheduler=client.scheduler.address)
    assert er.results == [2, 4, 6] and er.engine["scheduler"] == client.scheduler.address


def _double(x):
    return 2 * x
