"""Statistics: agreement with what each instrument reported (tolerances from psd_exports/SOURCES.md), with
`fluids` on the same discretised distributions, and analytic/round-trip properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labreduce.readers.psd import read_psd
from labreduce.psd import stats as S
from labreduce.psd.distribution import PSD, cumulative_at, rebin, truncate
from conftest import SHARED_DATA, need_shared

PSD_DIR = SHARED_DATA / "psd_exports"

MALVERN = ["paddy-r__PSD-Analyser__example1.csv", "paddy-r__PSD-Analyser__HO16.csv",
           "paddy-r__PSD-Analyser__example2.xlsx", "paddy-r__PSD-Analyser__mixed_honite_from_sorby_column.xlsx"]


@need_shared
@pytest.mark.parametrize("name", MALVERN)
def test_mastersizer_moment_means_and_percentiles(name):
    """Moment means within 0.1 %, percentiles within 1 % (SOURCES.md §1-2), for every record in the file."""
    d = read_psd(PSD_DIR / name)
    for p in d.distributions():
        rep = p.meta["reported"]
        assert S.d43(p) == pytest.approx(rep["d43_um"], rel=1e-3), p.name
        assert S.d32(p) == pytest.approx(rep["d32_um"], rel=1e-3), p.name
        pc = S.percentiles(p, (10, 50, 90), "pchip")
        for k in (10, 50, 90):
            assert pc[k] == pytest.approx(rep[f"dv{k}_um"], rel=1e-2), (p.name, k)


@need_shared
@pytest.mark.parametrize("name", MALVERN[2:])
def test_mastersizer_ssa_is_6_over_d32_at_unit_density(name):
    # SOURCES.md: for these files SSA (m²/g) = 6/(D32 · 1 g/cm³); printed to 3 significant figures
    d = read_psd(PSD_DIR / name)
    for p in d.distributions():
        rep = p.meta["reported"]["ssa_m2_g"]
        ours = S.specific_surface_area(p, density_kg_m3=1000.0) / 1000.0  # m²/kg -> m²/g
        # tolerance = the 0.1 % of D[3,2] plus half a unit of the 3rd printed significant figure
        assert abs(ours - rep) <= 1e-3 * rep + 0.5 * 10 ** (np.floor(np.log10(rep)) - 2), (p.name, ours, rep)


@need_shared
def test_ls230_exact_pair():
    """LS 230 run file: moments and linear-in-µm percentiles within 1e-4 of [SizeStats] (SOURCES.md §7)."""
    d = read_psd(PSD_DIR / "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls")
    p = d.distributions()[0]
    rep = d.records[0]["reported"]
    m = S.arithmetic_moments(p)
    assert m.mean == pytest.approx(rep["mean_um"], rel=1e-4)
    assert m.sd == pytest.approx(rep["sd_um"], rel=1e-4)
    assert m.variance == pytest.approx(rep["variance_um2"], rel=1e-4)
    assert m.skewness == pytest.approx(rep["skewness"], rel=1e-4)
    assert m.kurtosis == pytest.approx(rep["kurtosis"], rel=1e-4)  # excess kurtosis
    assert 100 * m.sd / m.mean == pytest.approx(rep["cv_pct"], rel=1e-4)
    pc = S.percentiles(p, (10, 50, 90), "linear")
    assert pc[10] == pytest.approx(rep["d10_um"], rel=1e-4)
    assert pc[50] == pytest.approx(rep["d50_um"], rel=1e-4)
    assert pc[50] == pytest.approx(rep["median_um"], rel=1e-4)
    assert pc[90] == pytest.approx(rep["d90_um"], rel=1e-4)
    assert S.modes(p)[0] == pytest.approx(rep["mode_um"], rel=1e-5)  # centre of the highest channel
    # [SizeStats] D(p,q) with p = q = 0: the geometric mean of the number distribution, D[0,0] (ISO 9276-2)
    ss = d.records[0]["size_stats"]
    assert (ss["p"], ss["q"]) == (0, 0)
    assert S.moment_mean(p, 0, 0) == pytest.approx(ss["D(p,q)"], rel=1e-4)
    # log interpolation is measurably different here: the convention matters
    assert abs(S.percentile(p, 10, "log") / rep["d10_um"] - 1) > 1e-4


@need_shared
def test_camsizer_percentiles_and_folk_ward_match_gs_package():
    """CAMSIZER .xle: Q3 interpolated linearly in µm reproduces GS-Package d05..d95 and Folk & Ward
    (SOURCES.md §4); the instrument's own x(Q3) within 1 %."""
    p = read_psd(PSD_DIR / "SKLEC-LAOLee__GS-Package__1_xc_min.xle").distributions("q3")[0]
    gs = read_psd(PSD_DIR / "SKLEC-LAOLee__GS-Package__test_AllData_20240729195152.csv").records[0]["reported"]
    inst = read_psd(PSD_DIR / "SKLEC-LAOLee__GS-Package__1_xc_min.xle").records[0]["reported"]
    for n in (5, 10, 16, 25, 50, 75, 84, 90, 95):
        x = S.percentile(p, n, "linear")
        assert x == pytest.approx(gs[f"x{n}_um"], rel=1e-5), n  # SOURCES.md: reproduced exactly (6 s.f.)
        assert x == pytest.approx(inst[f"x{n}_um"], rel=1e-2), n
    fw = S.folk_ward(p, "linear")
    assert fw.mean_um == pytest.approx(gs["dm_Folk_um"], abs=0.005)
    assert fw.sorting_phi == pytest.approx(gs["sigma_Folk"], abs=5e-4)
    assert fw.skewness == pytest.approx(gs["sk_Folk"], abs=5e-4)
    assert fw.kurtosis == pytest.approx(gs["kg_Folk"], abs=5e-4)
    # GS-Package's Dm is the volume-weighted mean D[4,3]; McManus mean and sorting are φ moments
    assert S.d43(p) == pytest.approx(gs["Dm_um"], abs=5e-4)
    lm = S.log_moments(p)
    assert lm.mean == pytest.approx(gs["dm_Mcmanus"], abs=5e-5)
    assert lm.sd == pytest.approx(gs["sigma_Mcmanus"], abs=5e-4)


# ---------------------------------------------------------------------------------------------- fluids

def _fluids_psd(p: PSD, on_centres=False):
    from fluids.particle_size_distribution import ParticleSizeDistribution

    order = int(p.basis[1])
    ds = p.centres("geometric") * 1e-6 if on_centres else p.edges_um * 1e-6
    return ParticleSizeDistribution(ds=list(ds), fractions=list(p.fractions), order=order)


def _real_distributions():
    out = []
    if not PSD_DIR.is_dir():
        return out
    for name in ("paddy-r__PSD-Analyser__HO16.csv", "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls",
                 "SKLEC-LAOLee__GS-Package__1_xc_min.xle", "masseygeo__GrainPy__FS21_001.xlsx",
                 "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV"):
        d = read_psd(PSD_DIR / name)
        out.extend(d.distributions("q3")[:1])
        out.extend(d.distributions("q0")[:1])
    return out


@need_shared
@pytest.mark.parametrize("p", _real_distributions(), ids=lambda p: f"{p.name}-{p.basis}")
def test_moment_means_agree_with_fluids(p):
    # fluids rejects a 0 lower edge for ln; CAMSIZER starts at 0 µm: drop that (empty) class for both
    if p.edges_um[0] == 0:
        p = PSD(p.edges_um[1:], p.fractions[1:], p.basis, p.name, p.record)
    fl = _fluids_psd(p)  # bins with edges: fluids uses the ASTM E799 class means of x^k
    flc = _fluids_psd(p, on_centres=True)  # one size per class: x_i^k with x_i the geometric centre
    for pq in [(1, 0), (2, 0), (3, 0), (3, 2), (4, 3), (2, 1)]:
        assert S.moment_mean(p, *pq, centre="e799") == pytest.approx(fl.mean_size(*pq) * 1e6, rel=1e-9), pq
        assert S.moment_mean(p, *pq, centre="geometric") == pytest.approx(flc.mean_size(*pq) * 1e6,
                                                                          rel=1e-9), pq
    assert np.allclose(S.number_fractions(p, "e799"), fl.number_fractions, rtol=1e-9, atol=1e-15)
    assert np.allclose(S.convert_basis(p, "q2", "geometric").fractions, flc.area_fractions, rtol=1e-9,
                       atol=1e-15)
    assert S.specific_surface_area(p, centre="geometric") == pytest.approx(flc.vssa * 1.0, rel=1e-9)


# ------------------------------------------------------------------------------------------- properties

def _lognormal_psd(x50=100.0, sigma_g=1.6, n=400, lo=1.0, hi=10000.0):
    from scipy.stats import norm

    edges = np.geomspace(lo, hi, n + 1)
    F = norm.cdf(np.log(edges / x50) / np.log(sigma_g))
    return PSD(edges, np.diff(F), "q3")


def test_lognormal_analytic_moments():
    """Volume log-normal (Hatch-Choate): D[4,3] = x50 exp(0.5 s²), D[3,2] = x50 exp(−0.5 s²), s = ln σg."""
    x50, sg = 100.0, 1.6
    p = _lognormal_psd(x50, sg, n=2000)
    s2 = np.log(sg) ** 2
    assert S.d43(p) == pytest.approx(x50 * np.exp(0.5 * s2), rel=1e-4)
    assert S.d32(p) == pytest.approx(x50 * np.exp(-0.5 * s2), rel=1e-4)
    assert S.moment_mean(p, 1, 0) == pytest.approx(x50 * np.exp(-2.5 * s2), rel=1e-3)
    for k, z in ((10, -1.2815515655446004), (50, 0.0), (90, 1.2815515655446004)):
        assert S.percentile(p, k, "log") == pytest.approx(x50 * sg ** z, rel=1e-4)
    # the q3* (per ln x) density of a volume log-normal is normal in ln x: its mode is x50
    assert S.modes(p, refine=True)[0] == pytest.approx(x50, rel=1e-4)
    assert S.modes(p)[0] == pytest.approx(x50, rel=np.log(10000) / 2000)  # within half a class
    fw = S.folk_ward(p, "log")
    from scipy.stats import norm

    z = norm.ppf
    sphi = np.log2(sg)  # a log-normal in x is normal in φ with σ = log2 σg
    assert fw.sorting_phi == pytest.approx(sphi * (2 * z(0.84) / 4 + 2 * z(0.95) / 6.6), rel=1e-4)
    assert fw.skewness == pytest.approx(0.0, abs=1e-4)
    assert fw.kurtosis == pytest.approx(z(0.95) / (2.44 * z(0.75)), rel=1e-4)
    assert fw.mean_um == pytest.approx(x50, rel=1e-4)


def test_basis_round_trip_and_hatch_choate():
    p = _lognormal_psd(n=600)
    back = S.convert_basis(S.convert_basis(p, "q0"), "q3")
    assert np.allclose(back.fractions, p.fractions, rtol=1e-9, atol=1e-15)
    # number-basis median of a volume log-normal: x50,0 = x50,3 exp(−3 s²)
    q0 = S.convert_basis(p, "q0")
    assert S.percentile(q0, 50, "log") == pytest.approx(100.0 * np.exp(-3 * np.log(1.6) ** 2), rel=1e-3)


def test_two_modes_found():
    from scipy.stats import norm

    e = np.geomspace(0.1, 200, 301)
    F = 0.3 * norm.cdf(np.log(e / 2.5) / 0.4) + 0.7 * norm.cdf(np.log(e / 30) / 0.3)
    m = S.modes(PSD(e, np.diff(F)), refine=True)
    assert len(m) == 2
    assert m[0] == pytest.approx(30, rel=0.02) and m[1] == pytest.approx(2.5, rel=0.03)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0, 10), min_size=3, max_size=30).filter(lambda v: sum(v) > 0.1),
       st.floats(0.01, 0.99))
def test_percentile_inverts_cumulative(vals, q):
    e = np.geomspace(1, 1000, len(vals) + 1)
    p = PSD(e, vals)
    for interp in ("linear", "log"):
        x = S.percentile(p, 100 * q, interp)
        assert cumulative_at(p, [x], interp)[0] == pytest.approx(q, abs=1e-9)


def test_rebin_conserves_and_truncate_renormalises():
    p = _lognormal_psd(n=200)
    grid = np.geomspace(1.0, 10000.0, 37)
    r = rebin(p, grid)
    assert r.meta["kept_fraction"] == pytest.approx(1.0)
    # cumulative at shared edges is preserved exactly
    assert np.allclose(cumulative_at(r, grid[1:]), cumulative_at(p, grid[1:]))
    t = truncate(p, 80.0)
    assert t.edges_um[-1] == 80.0 and t.fractions.sum() == pytest.approx(1.0)
    # truncation rescales: fractions below d_max scale by 1/Q(d_max)
    Q80 = cumulative_at(p, [80.0])[0]
    assert cumulative_at(t, [40.0])[0] == pytest.approx(cumulative_at(p, [40.0])[0] / Q80)


def test_span_uniformity_definitions():
    p = _lognormal_psd(n=1000)
    d = S.percentiles(p, (10, 50, 90))
    assert S.span(p) == pytest.approx((d[90] - d[10]) / d[50])
    x = p.centres()
    assert S.uniformity(p) == pytest.approx(np.sum(p.fractions * np.abs(d[50] - x)) / d[50])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0, 10), min_size=2, max_size=25).filter(lambda v: sum(v) > 0.1),
       st.floats(0.5, 500), st.floats(1.05, 3.0), st.sampled_from(["q0", "q2", "q3"]))
def test_random_distributions_agree_with_fluids(vals, x0, ratio, basis):
    from fluids.particle_size_distribution import ParticleSizeDistribution

    e = x0 * ratio ** np.arange(len(vals) + 1)
    p = PSD(e, vals, basis)
    fl = ParticleSizeDistribution(ds=list(e * 1e-6), fractions=list(p.fractions), order=int(basis[1]))
    for pq in [(1, 0), (3, 2), (4, 3), (3, 0)]:
        assert S.moment_mean(p, *pq, centre="e799") == pytest.approx(fl.mean_size(*pq) * 1e6, rel=1e-9)
    assert np.allclose(S.convert_basis(p, "q3", "e799").fractions, fl.fractions, rtol=1e-9, atol=1e-14)


def test_pchip_percentiles_equal_a_direct_root_of_scipys_interpolant():
    """The local-cubic root (fast path) against brentq on scipy's PchipInterpolator of Q_r(ln x): random uni- and
    bimodal PSDs with empty classes (flat stretches of the cumulative curve)."""
    from scipy.interpolate import PchipInterpolator
    from scipy.optimize import brentq

    from labreduce.psd.distribution import PSD
    from labreduce.psd.stats import percentile

    rng = np.random.default_rng(3)
    e = np.geomspace(0.1, 3000, 81)
    x = np.sqrt(e[1:] * e[:-1])
    for _ in range(40):
        f = sum(w * np.exp(-0.5 * (np.log(x / m) / s) ** 2) for w, m, s in
                zip(rng.uniform(0.2, 1, 2), rng.uniform(5, 1500, 2), rng.uniform(0.1, 0.8, 2)))
        f[rng.random(f.size) < 0.2] = 0.0
        psd = PSD(e, f)
        Q = np.concatenate([[0.0], np.cumsum(psd.fractions)])
        Q[-1] = 1.0
        ref = PchipInterpolator(np.log(e), Q)
        for p in (1, 5, 10, 16, 25, 50, 75, 84, 90, 95, 99):
            got = percentile(psd, p, "pchip")
            i = int(np.searchsorted(Q, p / 100 - 1e-15))
            want = np.exp(brentq(lambda u: float(ref(u)) - p / 100, np.log(e[i - 1]), np.log(e[i]), xtol=1e-14))
            assert got == pytest.approx(want, rel=1e-9)
