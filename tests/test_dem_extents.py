"""CFD-DEM regional attrition (Eqs 4-44..4-55): analytic oracles from the synthetic design, streaming, fits."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labreduce.kinds.dem import reduction as D

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "raw_data" / "dem"


def _generator():
    spec = importlib.util.spec_from_file_location("generate_dem", ROOT / "scripts" / "generate_dem.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


G = _generator()
MAT = D.THESIS_MATERIAL
WINDOW = (G.T_SS, G.T_END)
# values are written with 10 significant digits: v, θ and the extents carry ~1e-10 relative rounding
RTOL = 1e-8


def expected_regions(sim: dict) -> dict:
    """Analytic regional extents of one synthetic simulation from its design (independent of the reduction)."""
    des = G.design(sim)
    d, rho, T, feed = des["d_p"], G.RHO_P, WINDOW[1] - WINDOW[0], G.FEED_RATE
    out = {}
    for region in ("1", "2", "3", "4", "5", "6", "7"):
        chip = {}
        for typ in ("pw", "pp"):
            levels = des["collisions"].get((region, typ), [])
            n = sum(k for _, _, k in levels)
            above = [(v, th, k) for v, th, k in levels
                     if v > math.sqrt(MAT["b_sp"] / (MAT["breakability"] * rho * d * math.sin(math.radians(th))))]
            na = sum(k for _, _, k in above)
            if na:
                v2 = sum(k * v * v for v, _, k in above) / na
                th = sum(k * math.radians(t) for _, t, k in above) / na
                R1 = MAT["breakability"] * rho * d * v2 * math.sin(th)
                term = R1 * (n / T / feed) * (na / n)
            else:
                term = 0.0
            chip[typ] = (2.0 if typ == "pp" else 1.0) * term
            chip[f"n_{typ}"] = n
            chip[f"eta_{typ}"] = na / n if n else float("nan")
        Np, Npw, speed, F = des["wear"][region]
        tau = Np / feed
        R_wear = MAT["alpha_wear"] * F * (tau * speed) * (Npw / Np) / MAT["hardness"]
        R_chip = chip["pw"] + chip["pp"]
        out[region] = {"R_chip_pw": chip["pw"], "R_chip_pp": chip["pp"], "R_chip": R_chip, "R_wear": R_wear,
                       "R_k": R_chip if region in ("1", "2") else R_wear, "n_col_pw": chip["n_pw"],
                       "n_col_pp": chip["n_pp"], "eta_pw": chip["eta_pw"], "y": Npw / Np, "tau_s": tau,
                       "F_n_N": F if Npw else float("nan"), "v_p_m_s": speed}  # no wall contact: no load
    out["R"] = 1.0 - np.prod([1.0 - out[r]["R_k"] for r in "1234567"])
    return out


@pytest.fixture(scope="module")
def campaign():
    from labreduce.kinds import dem as E

    return E.reduce(RAW)


@pytest.mark.parametrize("sim", G.SIMULATIONS, ids=[s["name"] for s in G.SIMULATIONS])
def test_regional_extents_match_the_analytic_design(campaign, sim):
    res = {s.name: s for s in campaign.simulations}[sim["name"]]
    exp = expected_regions(sim)
    assert res.window == pytest.approx(WINDOW, abs=1e-12)  # detected steady state: the ramp ends at 0.5 s
    reg = res.regional.set_index("region")
    for r in "1234567":
        e = exp[r]
        assert reg.loc[r, "n_col_pw"] == e["n_col_pw"] and reg.loc[r, "n_col_pp"] == e["n_col_pp"]
        for col in ("R_chip_pw", "R_chip_pp", "R_wear", "R_k", "y", "tau_s", "F_n_N", "v_p_m_s"):
            assert reg.loc[r, col] == pytest.approx(e[col], rel=RTOL, abs=1e-300, nan_ok=True), (r, col)
    assert res.R == pytest.approx(exp["R"], rel=RTOL)
    assert res.R < res.R_sum  # Eq 4-44: the product form is below the sum for positive R_k


def test_window_excludes_the_transient_and_given_window_changes_the_answer(campaign):
    from labreduce.kinds import dem as E

    sim = G.SIMULATIONS[1]
    base = {s.name: s for s in campaign.simulations}[sim["name"]]
    # the transient's faster impacts (40 in region 1) are read but not counted
    assert base.counts["collisions_outside_window"] == 40
    wide = E.reduce(RAW / sim["name"], regions=RAW / "regions.toml", window=(0.0, 1.5))
    s = wide.simulations[0]
    assert s.window_method.startswith("given")
    assert s.regional.set_index("region").loc["1", "n_col_pw"] == expected_regions(sim)["1"]["n_col_pw"] + 40
    assert s.R != pytest.approx(base.R, rel=1e-3)


def test_streaming_in_small_chunks_equals_reading_whole():
    from labreduce.kinds import dem as E

    folder = RAW / "u20_mu0.3_d377"
    whole = E.reduce(folder, regions=RAW / "regions.toml", chunksize=10 ** 9).simulations[0]
    small = E.reduce(folder, regions=RAW / "regions.toml", chunksize=7).simulations[0]
    num = whole.regional.select_dtypes("number").columns
    np.testing.assert_allclose(small.regional[num].to_numpy(float), whole.regional[num].to_numpy(float),
                               rtol=1e-12, equal_nan=True)
    pd.testing.assert_frame_equal(small.histograms, whole.histograms)
    assert small.R == pytest.approx(whole.R, rel=1e-12)


def _write_sim(dest: Path, sim: dict, mirror_pp: bool = False, fmt: str = "edem") -> Path:
    rng = np.random.default_rng(3)
    des = G.design(sim)
    dest.mkdir(parents=True)
    coll = G.collision_table(sim, des, rng)
    if mirror_pp:
        pp = coll[coll["type"] == "pp"].copy()
        pp[["id1", "id2"]] = pp[["id2", "id1"]].to_numpy()
        coll = pd.concat([coll, pp]).sort_values("time", kind="stable").reset_index(drop=True)
    if fmt == "liggghts":
        G.write_liggghts_collisions(coll, dest / "collisions.dump")
    else:
        G.write_edem_collisions(coll, dest / "collisions.csv")
    G.particle_table(sim, des, rng).to_csv(dest / "particles.csv", index=False, float_format="%.12g")
    G.contact_table(sim, des, rng).to_csv(dest / "contacts.csv", index=False, float_format="%.12g")
    toml = (f'gas_velocity = {sim["u"]}\nsolids_loading = {sim["mu"]}\nparticle_diameter = "{sim["d_um"]} um"\n'
            f'feed_rate = {G.FEED_RATE}\n')
    if fmt == "liggghts":
        toml += G.LIGGGHTS_TOML
    (dest / "simulation.toml").write_text(toml)
    return dest


def test_mirrored_pp_rows_count_once_and_liggghts_equals_csv(tmp_path):
    from labreduce.kinds import dem as E

    sim = G.SIMULATIONS[4]  # μ = 1: many P-P collisions
    regions = RAW / "regions.toml"
    a = E.reduce(_write_sim(tmp_path / "a", sim), regions=regions).simulations[0]
    b = E.reduce(_write_sim(tmp_path / "b", sim, mirror_pp=True), regions=regions).simulations[0]
    c = E.reduce(_write_sim(tmp_path / "c", sim, fmt="liggghts"), regions=regions).simulations[0]
    exp = expected_regions(sim)
    n_pp = sum(exp[r]["n_col_pp"] for r in "1234567")
    assert b.counts["pp_mirrored_dropped"] == n_pp
    assert any(f.kind == "pp_mirrored" for f in b.flags)
    for s in (a, b):
        assert s.R == pytest.approx(exp["R"], rel=RTOL)
    # LIGGGHTS blocks sit on whole DEM steps (2.5 µs): times move, counts and extents do not
    assert c.R == pytest.approx(exp["R"], rel=RTOL)


def test_collision_averaging_equals_region_averaging_when_angles_are_uniform():
    # with one angle per region and type above threshold the two averagings coincide; region 1 P-W has
    # several angles, so they differ there and only there
    from labreduce.kinds import dem as E

    folder = RAW / "u20_mu0.1_d377"
    reg = E.reduce(folder, averaging="region").simulations[0].regional.set_index("region")
    col = E.reduce(folder, averaging="collision").simulations[0].regional.set_index("region")
    assert col.loc["2", "R_chip_pp"] == pytest.approx(reg.loc["2", "R_chip_pp"], rel=1e-9)
    assert col.loc["2", "R_chip_pw"] == pytest.approx(reg.loc["2", "R_chip_pw"], rel=1e-9)
    assert col.loc["1", "R_chip_pw"] != pytest.approx(reg.loc["1", "R_chip_pw"], rel=1e-3)
    # per-collision sum of α ρ d v² sin θ over the design's levels
    sim = G.SIMULATIONS[1]
    des = G.design(sim)
    tot = 0.0
    for v, th, k in des["collisions"][("1", "pw")]:
        v0 = math.sqrt(MAT["b_sp"] / (MAT["breakability"] * G.RHO_P * des["d_p"] * math.sin(math.radians(th))))
        if v > v0:
            tot += k * MAT["breakability"] * G.RHO_P * des["d_p"] * v * v * math.sin(math.radians(th))
    assert col.loc["1", "R_chip_pw"] == pytest.approx(tot / (1.0 * G.FEED_RATE), rel=RTOL)


def test_power_law_across_simulations_is_the_log_linear_least_squares(campaign):
    ov = campaign.overall_table()
    X = np.column_stack([np.ones(len(ov)), np.log(ov["u_gas_m_s"]), np.log(ov["solids_loading"]),
                         np.log(ov["d_p_um"] * 1e-6)])
    coef, *_ = np.linalg.lstsq(X, np.log(ov["R"].to_numpy(float)), rcond=None)
    f = campaign.fits["R"]
    assert f.exponents["u_gas"] == pytest.approx(coef[1], rel=1e-9)
    assert f.exponents["mu"] == pytest.approx(coef[2], rel=1e-9)
    assert f.exponents["d_p"] == pytest.approx(coef[3], rel=1e-9)
    assert f.prefactor == pytest.approx(math.exp(coef[0]), rel=1e-9)


def test_kernel_is_simulation_derived_and_evaluates_to_the_fit(campaign):
    from labreduce import kinds
    from labreduce.kernels.evaluate import evaluate
    from labreduce.campaign.kernels import kernels_from_results

    ks = kernels_from_results([(kinds.get("dem"), campaign)])
    assert not ks.provenance.get("skipped")
    (k,) = [k for k in ks.kernels if k.name == "cyclone_cfd_dem"]
    assert k.source == "simulation" and k.type == "cyclone"
    f = campaign.fits["R"]
    u, d, mu = 22.0, 300e-6, 0.5
    got = evaluate(k, u_cyc_in=u, d_p=d, mu=mu)
    assert float(got) == pytest.approx(float(f.predict(u_gas=u, mu=mu, d_p=d)), rel=1e-9)


def test_transition_velocity_reproduces_table_3_3():
    # Table 3-3 v_p0 of the five F-CLC cuts at normal impact, ρ_p 3300, geometric-mean size (docs/decisions.md)
    cuts = np.array([(355, 400), (300, 355), (250, 280), (212, 250), (180, 212)], float) * 1e-6
    v0 = D.transition_velocity(np.sqrt(cuts[:, 0] * cuts[:, 1]), math.pi / 2, 3300.0, 2.69e-5, 2.32e-5)
    assert np.round(v0, 2).tolist() == [0.83, 0.89, 0.99, 1.07, 1.16]
    # Eq 4-46: an inclined impact needs 1/sqrt(sin θ) more speed
    assert D.transition_velocity(377.5e-6, math.pi / 6, 3300.0, 2.69e-5, 2.32e-5) == pytest.approx(
        D.transition_velocity(377.5e-6, math.pi / 2, 3300.0, 2.69e-5, 2.32e-5) * math.sqrt(2), rel=1e-12)


def test_steady_state_of_an_exponential_approach():
    t = np.linspace(0, 2.0, 201)
    tau, tol = 0.1, 0.05
    n = 1000.0 * (1 - np.exp(-t / tau))
    t_ss, plateau = D.detect_steady_state(t, n, tol=tol, tail_fraction=0.25)
    # plateau ≈ 1000 (tail mean); the band is entered where e^{-t/τ} = tol·plateau/1000 + (1 - plateau/1000)
    thr = -tau * math.log(1 - plateau / 1000 + tol * plateau / 1000)
    assert t_ss == pytest.approx(t[np.searchsorted(t, thr)], abs=1e-12)
    # ±20 % oscillation never settles into a ±5 % band
    assert D.detect_steady_state(t, 1000 + 200 * np.sin(20 * t), tol=0.05)[0] is None


def test_overall_extent_is_the_series_product():
    Rk = np.array([0.1, 0.2, 0.3])
    assert D.overall_extent(Rk) == pytest.approx(1 - 0.9 * 0.8 * 0.7, rel=1e-15)
    assert D.overall_extent([1e-6, 2e-6]) == pytest.approx(3e-6, rel=1e-5)  # ≈ Σ R_k when small


def test_coupling_force_that_settles_later_moves_the_window(tmp_path):
    from labreduce.kinds import dem as E

    sim = G.SIMULATIONS[1]
    d = _write_sim(tmp_path / "s", sim)
    t = G.sample_times()
    F = np.where(t < 0.8, 0.5 + t, 2.0)  # settles at 0.8 s, after the particle number (0.5 s)
    pd.DataFrame({"Time [s]": t, "Total Coupling Force [N]": F}).to_csv(d / "coupling.csv", index=False)
    s = E.reduce(d, regions=RAW / "regions.toml").simulations[0]
    assert s.window == pytest.approx((0.8, G.T_END), abs=1e-12)
    assert "coupling force" in s.window_method
    assert s.counts["t_ss_particles"] == pytest.approx(0.5, abs=1e-12)


def test_aggregated_particle_counts_give_the_same_wear(tmp_path):
    # a bin-group export (time, region, number of particles, mean speed) instead of one row per particle
    from labreduce.kinds import dem as E

    sim = G.SIMULATIONS[0]
    d = _write_sim(tmp_path / "s", sim)
    des = G.design(sim)
    rows = []
    for t in G.sample_times():
        frac = min(1.0, t / G.T_SS)
        for region, (Np, _, speed, _) in des["wear"].items():
            n = int(np.floor(Np * frac + 1e-9))
            if n:
                rows.append({"Time [s]": t, "Region": region, "Number of Particles": n, "Speed [m/s]": speed})
    pd.DataFrame(rows).to_csv(d / "particles.csv", index=False)
    s = E.reduce(d, regions=RAW / "regions.toml").simulations[0]
    exp = expected_regions(sim)
    reg = s.regional.set_index("region")
    for r in "34567":
        assert reg.loc[r, "R_wear"] == pytest.approx(exp[r]["R_wear"], rel=RTOL)
    assert s.R == pytest.approx(exp["R"], rel=RTOL)


def test_comparison_column_is_the_experimental_correlation(campaign):
    # spec ch4 §10: Eq 4-3 without b_cyc at 377.5 µm, μ 0.1: 7.73e-4 (16 m/s), 1.51e-3 (20), 2.61e-3 (24)
    ov = campaign.overall_table().set_index("simulation")
    got = ov.loc[["u16_mu0.1_d377", "u20_mu0.1_d377", "u24_mu0.1_d377"], "R_eq_4_3"].to_numpy()
    np.testing.assert_allclose(got, [7.73e-4, 1.51e-3, 2.61e-3], rtol=5e-3)  # the spec prints 3 digits


from hypothesis import given, settings as hsettings, strategies as st  # noqa: E402


@hsettings(max_examples=4, deadline=None)
@given(chunk=st.integers(min_value=13, max_value=400))
def test_any_chunk_size_gives_the_same_answer(chunk):
    from labreduce.kinds import dem as E

    folder = RAW / "u20_mu1_d377"
    ref = _reference_u20_mu1()
    got = E.reduce(folder, regions=RAW / "regions.toml", chunksize=chunk).simulations[0]
    assert got.R == pytest.approx(ref.R, rel=1e-12)
    assert got.regional["n_col_pp"].tolist() == ref.regional["n_col_pp"].tolist()


_REF = {}


def _reference_u20_mu1():
    from labreduce.kinds import dem as E

    if "r" not in _REF:
        _REF["r"] = E.reduce(RAW / "u20_mu1_d377", regions=RAW / "regions.toml", chunksize=10 ** 9).simulations[0]
    return _REF["r"]


def test_geometric_wall_contact_count_gives_the_same_extents():
    # the thesis's N_p,w: particles whose centre is within one particle size of the wall (wall_radius profile)
    from labreduce.kinds import dem as E

    res = E.reduce(RAW, wall_contact="geometry")
    for s in res.simulations:
        sim = next(x for x in G.SIMULATIONS if x["name"] == s.name)
        exp = expected_regions(sim)
        reg = s.regional.set_index("region")
        for r in "34567":
            assert reg.loc[r, "y"] == pytest.approx(exp[r]["y"], rel=RTOL)
        assert s.R == pytest.approx(exp["R"], rel=RTOL)


def test_region_labels_in_the_exports_need_no_regions_file(tmp_path):
    # exports that already carry a region column (e.g. EDEM bin groups): regions come from the labels and
    # both mechanisms count everywhere; the per-mechanism regional extents are unchanged
    from labreduce.kinds import dem as E
    from labreduce.readers import dem as P

    sim = G.SIMULATIONS[3]
    src = _write_sim(tmp_path / "src", sim)
    rs = P.load_regions(RAW / "regions.toml")
    d = tmp_path / "labelled" / "sim"
    d.mkdir(parents=True)
    for name in ("collisions.csv", "particles.csv", "contacts.csv"):
        df = pd.read_csv(src / name, dtype=str, keep_default_na=False)
        xyz = [c for c in df.columns if c.lower() in ("x", "y", "z") or c.lower().startswith("position ")]
        idx = rs.assign(*(df[c].astype(float).to_numpy() for c in xyz))
        df["Region"] = np.where(idx >= 0, np.array(rs.names + [""], dtype=object)[idx], "")
        assert len(xyz) == 3
        df.drop(columns=xyz).to_csv(d / name, index=False)
    (d / "simulation.toml").write_text((src / "simulation.toml").read_text())
    s = E.reduce(d).simulations[0]
    exp = expected_regions(sim)
    reg = s.regional.set_index("region")
    assert list(reg.index[:7]) == list("1234567")
    for r in "1234567":
        assert reg.loc[r, "mechanisms"] == "chipping+wear"
        assert reg.loc[r, "R_chip"] == pytest.approx(exp[r]["R_chip"], rel=RTOL, abs=1e-300)
        assert reg.loc[r, "R_wear"] == pytest.approx(exp[r]["R_wear"], rel=RTOL, abs=1e-300)
        assert reg.loc[r, "R_k"] == pytest.approx(exp[r]["R_chip"] + exp[r]["R_wear"], rel=RTOL)
