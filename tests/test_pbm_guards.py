"""PBM guards (issues 20 and 18): bad configuration values exit 2 naming the field, methods used where they fail
are refused or flagged (exit 3 with --strict), the mass balance is checked per step, work is bounded, and files
named by a configuration stay inside its folder. Runs are short (minutes of simulated time)."""
from __future__ import annotations

import json
import math

import pytest
from conftest import run_cli

from labreduce import pbm
from labreduce.core.errors import InputError
from labreduce.pbm import model as model_mod
from labreduce.pbm.model import build, run

BAD = [
    # wrong type in a field of each section
    (lambda r: r["simulation"].update(dt_s="0.5"), "simulation.dt_s"),
    (lambda r: r["simulation"].update(subtract_intercepts="yes"), "simulation.subtract_intercepts"),
    (lambda r: r["simulation"].update(edges_um=["a", "b", "c"]), "simulation.edges_um[0]"),
    (lambda r: r["simulation"].update(psd_times_days=5), "simulation.psd_times_days"),
    (lambda r: r["material"].update(name=5), "material.name"),
    (lambda r: r["gas"].update(name=["air"]), "gas.name"),
    (lambda r: r["units"][0].update(entrainment=3), "units[0].entrainment"),
    (lambda r: r["units"][1].update(attrition="yes"), "units[1].attrition"),
    (lambda r: r["units"][2].update({"from": 1}), "units[2].from"),
    (lambda r: r.update(name=["x"]), "name"),
    (lambda r: r["initial_psd"].update(kind="table", edges_um=[0, 100, "x"], fractions=[0.5, 0.5]),
     "initial_psd.edges_um[2]"),
    # out of physical range (issue 18's list)
    (lambda r: r["simulation"].update(n_classes=2e8), "simulation.n_classes"),
    (lambda r: r["simulation"].update(dt_s=1e-300), "simulation.dt_s"),
    (lambda r: r["simulation"].update(t_days=1e300), "simulation.t_days"),
    (lambda r: r["material"].update(rho_p=1.7e308), "material.rho_p"),
    (lambda r: r["material"].update(rho_p=1.0), "material.rho_p"),
    (lambda r: r["makeup"].update(tolerance=2.0), "makeup.tolerance"),
    (lambda r: r["initial_psd"].update(kind="table", edges_um=[300, 200, 100], fractions=[0.5, 0.5]),
     "initial_psd.edges_um"),
    (lambda r: r.update(model={"debris_beta_norm": "none"}), "model.debris_beta_norm"),
    (lambda r: r.update(model={"u_sup": 0.139}), "model.u_sup"),
]


@pytest.mark.parametrize("edit,field", BAD)
def test_bad_config_values_name_the_field(edit, field):
    raw = pbm.get_case("cfb-3")
    raw.setdefault("makeup", {})
    edit(raw)
    with pytest.raises(InputError) as e:
        pbm.parse(raw)
    assert e.value.field == field


@pytest.mark.parametrize("kernels,field", [({"ea1": -5.0}, "kernels.ea1"), ({"c_beta": 10.0}, "kernels.c_beta"),
                                           ({"beta_cyc": -0.2}, "kernels.beta_cyc"),
                                           ({"d_max_debris": 0.01}, "kernels.d_max_debris")])
def test_debris_shapes_the_method_cannot_represent_are_refused(kernels, field):
    """Negative or non-integrable betas and debris larger than its mother lost 1.7-3.8 % of the mass unflagged."""
    raw = pbm.get_case("cfb-3")
    raw["kernels"] = kernels
    with pytest.raises(InputError) as e:
        build(pbm.parse(raw))
    assert e.value.field == field


@pytest.mark.parametrize("opt,value,field", [("--days", "nan", "simulation.t_days"), ("--dt", "inf", "simulation.dt_s"),
                                             ("--dt", "0", "simulation.dt_s"), ("--dt", "-1", "simulation.dt_s"),
                                             ("--classes", "200000000", "simulation.n_classes")])
def test_cli_numbers_exit_2_naming_the_field(capsys, opt, value, field):
    code, _, err = run_cli("pbm", "run", "--case", "fb-2", opt, value, capsys=capsys)
    assert code == 2 and field in err and "Traceback" not in err


def test_broken_mass_balance_exits_2_naming_unit_and_step(monkeypatch):
    """A debris PSD whose fractions sum to 1.1 (a bug in a unit) is caught at the first step it acts."""
    cfg = pbm.build_case("fb-2")
    m = build(cfg, n_classes=60)
    good = model_mod.debris_cdfs

    def bad(model):
        c1, c2 = good(model)
        return c1 * 1.1, c2 * 1.1
    monkeypatch.setattr(model_mod, "debris_cdfs", bad)
    with pytest.raises(InputError) as e:
        run(m, scheme="fast", dt=1.0, t_days=0.0005)
    assert e.value.field == "mass_balance" and "bed" in str(e.value) and "step 1 " in str(e.value)


def test_mass_balance_holds_per_step_in_every_scheme():
    for scheme, dt in (("thesis", 0.5), ("fast", 600.0)):
        r = pbm.run_config(pbm.build_case("cfb-3"), scheme=scheme, dt=dt, t_days=0.01 if scheme == "thesis" else 0.5,
                           n_classes=60)
        assert r.mass_balance_rel_error < 1e-12


def test_tiny_inventory_is_refused_or_finishes_in_bounded_work(capsys):
    """1e-9 kg ran for more than 400 s (the fast scheme's sub-cycles grow as 1/M): now refused before running."""
    raw = pbm.get_case("cfb-3")
    raw["initial_psd"]["mass_kg"] = 1e-9
    with pytest.raises(InputError) as e:
        run(build(pbm.parse(raw), n_classes=60), scheme="fast", dt=600.0, t_days=10.0)
    assert e.value.field == "initial_psd.mass_kg"
    # the thesis scheme clips and flags instead: a short run finishes
    r = run(build(pbm.parse(raw), n_classes=60), scheme="thesis", dt=0.5, t_days=0.002)
    assert r.steps == 346 and r.mass_balance_rel_error < 1e-9


def _toml(path, body: str):
    src = (pbm.__path__[0] + "/data/cfb_default.toml")
    text = open(src).read()
    path.write_text(text + "\n" + body)
    return path


def test_kernel_outside_validity_is_flagged_and_strict_exits_3(tmp_path, capsys):
    """u_jet = 1000 m/s: the jet correlation is used far outside its range."""
    raw = open(pbm.__path__[0] + "/data/cfb_default.toml").read().replace("u_jet = 55.0", "u_jet = 1000.0")
    assert "u_jet = 1000.0" in raw
    cfg = tmp_path / "fast_jet.toml"
    cfg.write_text(raw)
    args = ["pbm", "run", "--config", cfg, "--scheme", "fast", "--dt", "60", "--days", "0.005", "--classes", "40",
            "--no-error-estimate"]
    code, out, _ = run_cli(*args, capsys=capsys)
    assert code == 0 and "kernel_validity" in out and "u_jet" in out
    code, _, _ = run_cli(*args, "--strict", capsys=capsys)
    assert code == 3


def test_too_few_classes_warns_with_the_estimated_error_and_strict_exits_3(capsys):
    """3-80 equal classes gave a CFB loss of about 0 g against 24 g without a word."""
    args = ["pbm", "run", "--case", "cfb-3", "--classes", "8", "--scheme", "fast", "--dt", "600", "--days", "1",
            "--json"]
    code, out, err = run_cli(*args, capsys=capsys)
    doc = json.loads(out)
    est = doc["discretisation_error"]
    assert code == 0 and "discretisation_error" in err
    assert est["n_classes"] == 8 and est["n_classes_companion"] == 4 and not est["within_tolerance"]
    assert est["worst"] is None or est["worst"] > 0.005
    code, _, _ = run_cli(*args, "--strict", capsys=capsys)
    assert code == 3


def test_config_paths_stay_inside_the_config_folder(tmp_path, capsys):
    """A path leaving the folder is refused naming the field, and nothing of the named file is echoed."""
    secret = tmp_path / "outside.csv"
    secret.write_text("SECRET-FIRST-LINE,1\n")
    folder = tmp_path / "cfg"
    folder.mkdir()
    for i, p in enumerate(("../outside.csv", str(secret))):
        cfg = _toml(folder / f"c{i}.toml", "")
        text = cfg.read_text().replace('kind = "gaussian"', f'kind = "file"\npath = "{p}"')
        cfg.write_text(text)
        code, out, err = run_cli("pbm", "run", "--config", cfg, "--days", "0.001", capsys=capsys)
        assert code == 2 and "initial_psd.path" in err and "SECRET" not in err + out
    (folder / "link.csv").symlink_to(secret)
    cfg = folder / "c0.toml"
    cfg.write_text(cfg.read_text().replace("../outside.csv", "link.csv"))
    code, out, err = run_cli("pbm", "run", "--config", cfg, "--days", "0.001", capsys=capsys)
    assert code == 2 and "initial_psd.path" in err and "SECRET" not in err + out


def test_factorial_area_is_one_for_integer_exponents_and_the_option_conserves_mass():
    assert model_mod.factorial_area(3.0, 4.0) == pytest.approx(1.0, rel=1e-12)
    # real exponents: prefactor (a'+b'+1)!/(a'! b'!) of the integer parts times B(a+1, b+1)
    a, b = 1.5, 49.7
    expected = math.factorial(51) / (math.factorial(1) * math.factorial(49)) * math.exp(
        math.lgamma(2.5) + math.lgamma(50.7) - math.lgamma(53.2))
    assert model_mod.factorial_area(a, b) == pytest.approx(expected, rel=1e-12)
    raw = pbm.get_case("cfb-3")
    raw["model"] = {"debris_beta_norm": "factorial"}
    r1 = pbm.run_config(pbm.parse(raw), numerics="converged", t_days=0.5, n_classes=60)
    r0 = pbm.run_config(pbm.build_case("cfb-3"), numerics="converged", t_days=0.5, n_classes=60)
    assert r1.mass_balance_rel_error < 1e-12 and r1.mass_lost != pytest.approx(r0.mass_lost, rel=1e-3)
