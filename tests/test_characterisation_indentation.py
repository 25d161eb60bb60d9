"""Nano-indentation: Oliver-Pharr relations (Eqs 2-1..2-4), forward/inverse round trips, parser units, bad input."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from labreduce.cli.main import main
from labreduce.readers.indentation import IndentCurve, read_indentation_file
from labreduce.kinds.indentation import reduce_indentation
from labreduce.kinds.indentation import reduction as ind

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    spec = importlib.util.spec_from_file_location("gen_char", ROOT / "scripts" / "generate_characterisation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "characterisation"
    _generator().main(out)
    return out


def _clean_curve(E, H, F_max, m, n=200):
    """A noise-free load-unload curve from the forward Oliver-Pharr relations."""
    g = ind.forward_indent(E, H, F_max, m)
    hl = np.linspace(0, g["h_max"], n)
    Fl = F_max * (hl / g["h_max"]) ** 2
    Fu = np.linspace(F_max, 0.02 * F_max, n)[1:]
    hu = g["h_f"] + (Fu / g["alpha"]) ** (1 / m)
    h, F = np.r_[hl, hu], np.r_[Fl, Fu]
    return IndentCurve("c", Path("c.csv"), h, F, np.arange(len(h)) * 0.1, np.arange(len(h)) + 2, material="M")


@pytest.mark.parametrize("E,H,F_max,m", [(192.5e9, 5.2e9, 25e-3, 1.4), (41.4e9, 2.9e9, 25e-3, 1.25),
                                         (70e9, 9e9, 5e-3, 1.6), (400e9, 20e9, 100e-3, 1.5)])
def test_noise_free_round_trip_recovers_E_and_H(E, H, F_max, m):
    res, flags = ind.analyse_curve(_clean_curve(E, H, F_max, m))
    assert res.valid and not flags
    assert res.E == pytest.approx(E, rel=1e-6)
    assert res.H == pytest.approx(H, rel=1e-6)
    assert res.fit.m == pytest.approx(m, rel=1e-5)


def test_equations_2_1_to_2_4_by_hand():
    S, A = 4.0e5, 5.0e-12
    assert ind.reduced_modulus(S, A) == pytest.approx(math.sqrt(math.pi) / 2 * S / math.sqrt(A))
    assert ind.contact_area(400e-9) == pytest.approx(24.5 * (400e-9) ** 2)
    assert ind.hardness(25e-3, A) == pytest.approx(5e9)
    # Eq 2-3 both ways, and a rigid indenter gives E_r = E/(1 - nu^2)
    E = 192.5e9
    Er = ind.reduced_from_sample(E)
    assert ind.sample_modulus(Er) == pytest.approx(E, rel=1e-12)
    assert ind.reduced_from_sample(E, nu=0.3, E_ind=1e30) == pytest.approx(E / (1 - 0.09))
    assert math.isnan(ind.sample_modulus(2000e9))  # stiffer than the indenter allows


def test_table_2_5_format():
    assert ind.table_2_5_text(192.5, 0.03) == "192.5 (CV=3%)"
    assert ind.table_2_5_text(2.9, 0.20) == "2.9 (CV=20%)"


def test_example_data_round_trip_within_reported_spread(campaign):
    r = reduce_indentation(campaign / "indentation")
    mv = r.material_values()
    # generated with exactly the Table 2-5 sample means and CVs; measurement noise on top
    for mat, E, H, n in (("F-CLC", 192.5, 5.2, 12), ("E-CLC", 41.4, 2.9, 3)):
        g = mv[mat]
        assert g["n_valid"] == n and g["nominal_load_mN"] == 25.0
        assert abs(g["E_GPa"]["mean"] - E) <= 2 * g["E_GPa"]["se"]
        assert abs(g["H_GPa"]["mean"] - H) <= 2 * g["H_GPa"]["se"]
        assert g["E_GPa"]["ci95"][0] < E < g["E_GPa"]["ci95"][1]
    kinds = {(f.kind, f.where.split(" ")[0]) for f in r.flags}
    for name in ("F-CLC-75mN-01.csv", "F-CLC-75mN-02.csv", "F-CLC-150mN-03.csv"):
        assert ("negative_unloading_slope", name) in kinds
    pop = [f for f in r.flags if f.kind == "pop_in"]
    assert sorted({f.where.split(" ")[0] for f in pop}) == [f"E-CLC.xlsx[E-CLC-25mN-P0{i}]" for i in (1, 2, 3)]
    rows = {row["material"]: row for row in r.summary_rows()}
    assert rows["F-CLC"]["E_GPa"] == pytest.approx(mv["F-CLC"]["E_GPa"]["mean"]) and rows["E-CLC"]["n"] == 3
    # no false pop-ins or slope flags on the good indents
    assert all(i.valid for i in r.indents if "P0" not in i.name and i.nominal_load_N == 25e-3)


def test_keep_pop_ins_setting_changes_membership(campaign):
    r = reduce_indentation(campaign / "indentation", exclude_pop_ins=False)
    assert r.material_values()["E-CLC"]["n_valid"] == 6


def test_txt_in_um_and_uN_equals_csv_in_nm_and_mN(tmp_path):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=30)
    t = c.time_s
    (tmp_path / "a.csv").write_text("material: X\nDepth (nm),Load (mN),Time (s)\n" + "\n".join(
        f"{h * 1e9:.6f},{F * 1e3:.8f},{s:.2f}" for h, F, s in zip(c.depth_m, c.load_N, t)))
    (tmp_path / "b.txt").write_text("material\tX\nDisplacement [um]\tForce [uN]\tTime [s]\n" + "\n".join(
        f"{h * 1e6:.9f}\t{F * 1e6:.5f}\t{s:.2f}" for h, F, s in zip(c.depth_m, c.load_N, t)))
    a, = read_indentation_file(tmp_path / "a.csv")
    b, = read_indentation_file(tmp_path / "b.txt")
    assert a.material == b.material == "X"
    np.testing.assert_allclose(a.depth_m, b.depth_m, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(a.load_N, b.load_N, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.depth_m, c.depth_m, rtol=1e-6, atol=1e-14)


def _write(tmp_path, name, header, rows, meta=()):
    p = tmp_path / name
    p.write_text("\n".join([*meta, header, *(",".join(map(str, r)) for r in rows)]) + "\n")
    return p


def _run_bad(path, capsys):
    code = main(["reduce", "indentation", str(path)])
    err = capsys.readouterr().err
    return code, err


def test_no_unloading_branch_exit_2_names_file_and_row(tmp_path, capsys):
    rows = [(h, 25 * (h / 500) ** 2, i * 0.1) for i, h in enumerate(np.linspace(0, 500, 20))]
    p = _write(tmp_path, "load_only.csv", "Depth (nm),Load (mN),Time (s)", rows)
    code, err = _run_bad(p, capsys)
    assert code == 2
    assert "load_only.csv" in err and "row 21" in err and "unloading" in err


def test_non_monotonic_time_exit_2_names_row(tmp_path, capsys):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=20)
    t = c.time_s.copy()
    t[7] = t[5]  # data row 8 -> file line 1 (header) + 8 = 9
    rows = [(h * 1e9, F * 1e3, s) for h, F, s in zip(c.depth_m, c.load_N, t)]
    p = _write(tmp_path, "time.csv", "Depth (nm),Load (mN),Time (s)", rows)
    code, err = _run_bad(p, capsys)
    assert code == 2
    assert "time.csv" in err and "row 9" in err and "time is not increasing" in err


@pytest.mark.parametrize("header,meta", [("Depth (nm),Load (N),Time (s)", ()),
                                         ("Depth (nm),Load,Time (s)", ("load_unit: N",))])
def test_mN_values_in_a_column_declared_N_exit_2(tmp_path, capsys, header, meta):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=20)
    rows = [(h * 1e9, F * 1e3, s) for h, F, s in zip(c.depth_m, c.load_N, c.time_s)]  # mN numbers
    p = _write(tmp_path, "units.csv", header, rows, meta)
    code, err = _run_bad(p, capsys)
    assert code == 2
    i_peak = int(np.argmax(c.load_N))
    assert "units.csv" in err and f"row {i_peak + 2 + len(meta)}" in err and "instrument maximum" in err
    assert "mN under a column declared N" in err


def test_declared_max_load_disagreeing_exit_2(tmp_path, capsys):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=20)
    rows = [(h * 1e9, F, s) for h, F, s in zip(c.depth_m, c.load_N, c.time_s)]  # N numbers under mN
    p = _write(tmp_path, "decl.csv", "Depth (nm),Load (mN),Time (s)", rows, ("max_load: 20 mN",))
    code, err = _run_bad(p, capsys)
    assert code == 2 and "decl.csv" in err and "declared maximum load" in err


def test_declared_unit_contradicting_header_exit_2(tmp_path, capsys):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=20)
    rows = [(h * 1e9, F * 1e3, s) for h, F, s in zip(c.depth_m, c.load_N, c.time_s)]
    p = _write(tmp_path, "contra.csv", "Depth (nm),Load (mN),Time (s)", rows, ("load_unit: N",))
    code, err = _run_bad(p, capsys)
    assert code == 2 and "contra.csv" in err and "row 1" in err and "contradicts" in err


def test_cli_json_and_committed_example_is_regenerated_identically(campaign, capsys):
    import json

    assert main(["reduce", "indentation", str(campaign / "indentation"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["table_2_5"]["E-CLC"]["E_GPa"] == "41.4 (CV=11%)"
    committed = ROOT / "raw_data" / "characterisation"
    if committed.is_dir():
        for f in sorted((campaign / "indentation" / "F-CLC").glob("*")):
            assert f.read_bytes() == (committed / "indentation" / "F-CLC" / f.name).read_bytes(), f.name


def test_units_row_under_header_and_no_time_column(tmp_path):
    c = _clean_curve(100e9, 6e9, 20e-3, 1.4, n=30)
    p = tmp_path / "agilent.csv"
    p.write_text("Displacement Into Surface,Load On Sample\nnm,mN\n" + "\n".join(
        f"{h * 1e9:.6f},{F * 1e3:.8f}" for h, F in zip(c.depth_m, c.load_N)))
    curve, = read_indentation_file(p)
    assert curve.time_s is None and curve.units == {"depth": "nanometer", "load": "millinewton"}
    assert curve.rows[0] == 3
    res, _ = ind.analyse_curve(curve)
    assert res.E == pytest.approx(100e9, rel=1e-4) and res.H == pytest.approx(6e9, rel=1e-4)


def test_fit_standard_error_matches_the_scatter_of_noisy_repeats():
    """The per-indent E standard error (fit SE of S, propagated) describes the real scatter of E over repeats of
    the same indent with fresh noise: their ratio is near 1 (chi-square bounds for 40 repeats: 0.78..1.22)."""
    gen = _generator()
    rng = np.random.default_rng(7)
    E_hat, se = [], []
    for _ in range(40):
        df = gen.indent_curve(rng, 192.5e9, 5.2e9, 25e-3, 1.4)
        c = IndentCurve("n", Path("n.csv"), df.h.values, df.F.values, df.t.values, np.arange(len(df)) + 2,
                        material="M")
        r, _ = ind.analyse_curve(c)
        E_hat.append(r.E)
        se.append(r.E_stderr)
    ratio = np.std(E_hat, ddof=1) / np.mean(se)
    assert 0.7 < ratio < 1.4
    assert abs(np.mean(E_hat) - 192.5e9) < 3 * np.std(E_hat, ddof=1) / np.sqrt(40)  # unbiased


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(E=st.floats(20e9, 600e9), H=st.floats(0.5e9, 30e9), F_max=st.floats(1e-3, 400e-3), m=st.floats(1.1, 1.9),
       nu=st.floats(0.0, 0.45))
def test_forward_inverse_property(E, H, F_max, m, nu):
    g = ind.forward_indent(E, H, F_max, m, nu=nu)
    # the forward geometry satisfies every relation the inverse uses
    assert g["h_max"] - 0.75 * F_max / g["S"] == pytest.approx(g["h_c"], rel=1e-10)
    assert ind.hardness(F_max, ind.contact_area(g["h_c"])) == pytest.approx(H, rel=1e-10)
    Er = ind.reduced_modulus(g["S"], ind.contact_area(g["h_c"]))
    assert ind.sample_modulus(Er, nu=nu) == pytest.approx(E, rel=1e-9)
    assert m * g["alpha"] * (g["h_max"] - g["h_f"]) ** (m - 1) == pytest.approx(g["S"], rel=1e-10)


def test_cli_constants_enter_eq_2_1_and_2_3_as_stated(campaign, capsys):
    """--nu rescales E by (1 − ν²) at fixed E_r (Eq 2-3); β divides E_r (Eq 2-1 with the Oliver-Pharr factor)."""
    import json

    path = str(campaign / "indentation" / "F-CLC")
    docs = {}
    for key, extra in (("base", []), ("nu", ["--nu", "0.3"]), ("beta", ["--set", "beta=1.034"])):
        assert main(["reduce", "indentation", path, "--json", *extra]) == 0
        docs[key] = {r["indent"]: r for r in json.loads(capsys.readouterr().out)["indents"] if r["valid"]}
    for name, r in docs["base"].items():
        assert docs["nu"][name]["E_r_GPa"] == pytest.approx(r["E_r_GPa"], rel=1e-12)
        assert docs["nu"][name]["E_GPa"] / r["E_GPa"] == pytest.approx((1 - 0.09) / (1 - 0.0625), rel=1e-9)
        assert docs["beta"][name]["E_r_GPa"] == pytest.approx(r["E_r_GPa"] / 1.034, rel=1e-9)
        assert docs["beta"][name]["H_GPa"] == pytest.approx(r["H_GPa"], rel=1e-12)  # H does not involve β
