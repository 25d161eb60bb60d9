"""CFD-DEM readers: header mapping, units, regions file, and bad input -> exit 2 naming file/row/column."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.readers import dem as P

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "raw_data" / "dem"
SIM = "u20_mu0.1_d377"


@pytest.fixture()
def sim(tmp_path) -> Path:
    d = tmp_path / SIM
    shutil.copytree(RAW / SIM, d)
    shutil.copy(RAW / "regions.toml", tmp_path / "regions.toml")
    return d


def _run(capsys, *argv):
    code = main(["reduce", "dem", *map(str, argv)])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _edit_line(path: Path, lineno: int, old: str, new: str) -> None:
    lines = path.read_text().splitlines()
    assert old in lines[lineno - 1]
    lines[lineno - 1] = lines[lineno - 1].replace(old, new, 1)
    path.write_text("\n".join(lines) + "\n")


def test_cli_json_round_trip(capsys, sim):
    code, out, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml", "--json")
    assert code == 0, err
    doc = json.loads(out)
    (s,) = doc["simulations"]
    assert s["name"] == SIM and [r["region"] for r in s["regions"]][:7] == list("1234567")
    assert 0 < s["R"] < s["R_sum"]


def test_cli_writes_tables_figures_and_report(capsys, tmp_path):
    code, out, err = _run(capsys, RAW, "--regions", RAW / "regions.toml", "--out", tmp_path / "out")
    assert code == 0, err
    d = tmp_path / "out" / "dem"
    for name in ("dem_overall.csv", "dem_regions.csv", "dem_distributions.csv", "dem_power_law.csv",
                 "dem_regional_extent.png", "dem_collision_parameters.png", "summary.json"):
        assert (d / name).is_file(), name
    assert (tmp_path / "out" / "dem_report.pdf").stat().st_size > 10_000


def test_missing_velocity_column_names_file_and_column(capsys, sim):
    f = sim / "collisions.csv"
    _edit_line(f, 1, "Tangential Relative Velocity [m/s]", "Something Else")
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml")
    assert code == 2
    assert "collisions.csv" in err and "row 1" in err and "velocity" in err


def test_non_numeric_cell_names_row_and_column(capsys, sim):
    f = sim / "collisions.csv"
    lines = f.read_text().splitlines()
    cells = lines[9].split(",")
    cells[4] = "fast"  # Normal Relative Velocity of data row 9 = line 10
    lines[9] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml", "--chunk-rows", "4")
    assert code == 2
    assert "row 10" in err and "Normal Relative Velocity [m/s]" in err and "'fast'" in err


def test_non_numeric_in_liggghts_dump_names_the_line(capsys, tmp_path):
    d = tmp_path / "u24"
    shutil.copytree(RAW / "u24_mu0.1_d377", d)
    f = d / "collisions.dump"
    lines = f.read_text().splitlines()
    i = next(i for i, s in enumerate(lines) if s.startswith("ITEM: ENTRIES")) + 1
    cells = lines[i].split()
    cells[2] = "x1"
    lines[i] = " ".join(cells)
    f.write_text("\n".join(lines) + "\n")
    code, _, err = _run(capsys, d, "--regions", RAW / "regions.toml")
    assert code == 2 and f"row {i + 1}" in err and "c_col[3]" in err


def test_time_going_backwards_is_refused(capsys, sim):
    f = sim / "particles.csv"
    lines = f.read_text().splitlines()
    lines[1], lines[-1] = lines[-1], lines[1]
    f.write_text("\n".join(lines) + "\n")
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml")
    assert code == 2 and "time goes backwards" in err and "particles.csv" in err


def test_overlapping_regions_are_refused(capsys, sim):
    r = sim.parent / "regions.toml"
    r.write_text(r.read_text().replace("z = [0.10, 0.12]", "z = [0.10, 0.125]"))
    code, _, err = _run(capsys, sim, "--regions", r)
    assert code == 2 and "regions '" in err and "overlap" in err and "regions.toml" in err


def test_wrapping_phi_interval_overlap_is_found(tmp_path):
    r = tmp_path / "r.toml"
    r.write_text('coordinates = "cylindrical"\n[[region]]\nname = "a"\nphi = [300, 30]\n'
                 '[[region]]\nname = "b"\nphi = [20, 90]\n')
    with pytest.raises(InputError, match="'a' and 'b' overlap"):
        P.load_regions(r)
    r.write_text('coordinates = "cylindrical"\n[[region]]\nname = "a"\nphi = [300, 30]\n'
                 '[[region]]\nname = "b"\nphi = [30, 300]\n')
    rs = P.load_regions(r)
    # φ = 0° and 359° fall in the wrapping region a, 180° in b
    idx = rs.assign(np.array([1.0, np.cos(np.radians(359)), -1.0]), np.array([0.0, np.sin(np.radians(359)), 0.0]),
                    np.zeros(3))
    assert idx.tolist() == [0, 0, 1]


def test_unknown_region_label_names_the_row(capsys, tmp_path):
    d = tmp_path / "lab"
    d.mkdir()
    (d / "collisions.csv").write_text("time,type,vn,vt,region\n0.1,pw,3,4,1\n0.2,pw,3,4,9\n")
    (d / "simulation.toml").write_text('particle_diameter = "377.5 um"\nfeed_rate = 100\n'
                                       '[window]\nstart = 0\nend = 1\n')
    code, _, err = _run(capsys, d, "--regions", RAW / "regions.toml")
    assert code == 2 and "unknown region" in err and "row 3" in err and "'9'" in err


def test_bad_regions_files(tmp_path):
    r = tmp_path / "r.toml"
    cases = {
        'coordinates = "polar"\n[[region]]\nname = "1"\n': "unknown coordinate system",
        '[[region]]\nname = "1"\nr = [0, 1]\n': "unknown key for cartesian",
        '[[region]]\nname = "1"\nz = [2, 1]\n': "lower bound not below",
        '[[region]]\nname = "1"\n[[region]]\nname = "1"\nz = [0, 1]\n': "duplicate region name",
        '[[region]]\nname = "1"\nmechanisms = ["melting"]\n': "unknown mechanism",
        '[[region]\nname = "1"\n': "not valid TOML",
        'colour = "red"\n[[region]]\nname = "1"\n': "unknown key",
    }
    for text, msg in cases.items():
        r.write_text(text)
        with pytest.raises(InputError, match=msg):
            P.load_regions(r)


def test_header_units_are_converted(tmp_path):
    f = tmp_path / "collisions.csv"
    f.write_text("Time [ms],Type,Impact Velocity [mm/s],Impact Angle [deg],d_p_um,region\n"
                 "100,pw,5000,30,377.5,1\n200,pp,2000,90,377.5,1\n")
    c = pd.concat(list(P.iter_csv_chunks(f, P.COLLISIONS)), ignore_index=True)
    assert c["time"].tolist() == pytest.approx([0.1, 0.2])
    assert c["v"].tolist() == pytest.approx([5.0, 2.0])
    assert c["angle"].tolist() == pytest.approx([np.pi / 6, np.pi / 2])
    assert c["diameter"].tolist() == pytest.approx([377.5e-6] * 2)
    assert P.collision_is_pw(c, f).tolist() == [True, False]


def test_unknown_collision_type_is_an_error(tmp_path):
    f = tmp_path / "collisions.csv"
    f.write_text("time,type,vn,vt,region\n0.1,pw,3,4,1\n0.2,bounce,3,4,1\n")
    c = pd.concat(list(P.iter_csv_chunks(f, P.COLLISIONS)), ignore_index=True)
    with pytest.raises(InputError, match="unknown collision type") as e:
        P.collision_is_pw(c, f)
    assert e.value.row == 3 and e.value.column == "type"


def test_chunks_never_split_a_write_out_time(tmp_path):
    f = tmp_path / "particles.csv"
    rows = ["time,id,region"] + [f"{t},{i},1" for t in (0.1, 0.2, 0.3) for i in range(5)]
    f.write_text("\n".join(rows) + "\n")
    chunks = list(P.iter_csv_chunks(f, P.PARTICLES, chunksize=3))
    assert sum(len(c) for c in chunks) == 15
    for c in chunks:
        for t in c["time"].unique():
            assert (c["time"] == t).sum() == 5
    assert chunks[0]["_row"].iloc[0] == 2  # line numbers as a person sees them


def test_missing_feed_rate_is_an_input_error(capsys, sim):
    t = sim / "simulation.toml"
    t.write_text("\n".join(l for l in t.read_text().splitlines()
                           if not l.startswith(("feed_rate", "gas_velocity"))) + "\n")
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml")
    assert code == 2 and "feed_rate" in err


def test_separate_pw_and_pp_files_with_constant_type(tmp_path):
    # EDEM can export P-W and P-P collisions to separate files without a type column
    from labreduce.kinds import dem as E

    src = RAW / SIM
    d = tmp_path / "split"
    shutil.copytree(src, d)
    df = pd.read_csv(d / "collisions.csv", dtype={"Particle 2 ID": str})
    (d / "collisions.csv").unlink()
    for typ in ("pw", "pp"):
        df[df["Type"] == typ].drop(columns=["Type", "Particle 2 ID"]).to_csv(d / f"collisions_{typ}.csv",
                                                                           index=False, float_format="%.10g")
    with open(d / "simulation.toml", "a") as fh:
        fh.write('\n[constants."collisions_pw.csv"]\ntype = "pw"\n[constants."collisions_pp.csv"]\ntype = "pp"\n')
    a = E.reduce(src, regions=RAW / "regions.toml").simulations[0]
    b = E.reduce(d, regions=RAW / "regions.toml").simulations[0]
    assert b.R == pytest.approx(a.R, rel=1e-12)
    assert b.regional["n_col_pp"].sum() == a.regional["n_col_pp"].sum() > 0


def test_without_a_type_or_partner_the_collision_type_is_asked_for(capsys, tmp_path):
    d = tmp_path / "s"
    d.mkdir()
    (d / "collisions.csv").write_text("time,vn,vt,region\n0.1,3,4,1\n")
    (d / "simulation.toml").write_text('particle_diameter = "377.5 um"\nfeed_rate = 10\n[window]\nstart = 0\nend = 1\n')
    code, _, err = _run(capsys, d, "--regions", RAW / "regions.toml")
    assert code == 2 and "collision type" in err and "collisions.csv" in err


def test_partner_id_decides_the_collision_type_without_a_type_column(tmp_path):
    f = tmp_path / "collisions.csv"
    f.write_text("Time [s],Particle 1 ID,Particle 2 ID,vn,vt,region\n"
                 "0.1,1,,3,4,1\n0.2,1,12,3,4,1\n0.3,2,-1,3,4,1\n0.4,3,Geometry Wall,3,4,1\n")
    c = pd.concat(list(P.iter_csv_chunks(f, P.COLLISIONS)), ignore_index=True)
    assert P.collision_is_pw(c, f).tolist() == [True, False, True, True]


def test_a_record_that_never_settles_asks_for_a_window(capsys, sim):
    f = sim / "particles.csv"
    df = pd.read_csv(f)
    t = df["Time [s]"].to_numpy()
    keep = np.random.default_rng(0).random(len(df)) < np.clip(t / 1.5, 0.05, 1.0)  # count still rising at the end
    df[keep].to_csv(f, index=False)
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml")
    assert code == 2 and "no steady state" in err and "window" in err
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml", "--window", "1.0", "1.5")
    assert code == 0, err


def test_wall_profile_is_validated(tmp_path):
    r = tmp_path / "r.toml"
    r.write_text('wall_radius = [[0, 0.01], [0.1, 0.02]]\n[[region]]\nname = "1"\n')
    with pytest.raises(InputError, match="needs cylindrical"):
        P.load_regions(r)
    r.write_text('coordinates = "cylindrical"\nwall_radius = [[0.1, 0.01], [0.0, 0.02]]\n[[region]]\nname = "1"\n')
    with pytest.raises(InputError, match="rise in z"):
        P.load_regions(r)
    r.write_text('coordinates = "cylindrical"\nlength_unit = "mm"\nwall_radius = [[0, 5], [80, 20]]\n'
                 '[[region]]\nname = "1"\n')
    rs = P.load_regions(r)
    # halfway up the cone the wall is at 12.5 mm; a point at r = 10 mm is 2.5 mm from it
    assert rs.wall_gap(np.array([0.010]), np.array([0.0]), np.array([0.040])) == pytest.approx([0.0025])


def test_implausible_unit_and_non_utf8_files_are_refused(capsys, sim, tmp_path):
    f = sim / "collisions.csv"
    _edit_line(f, 1, "Position X [m]", "Position X [furlong]")  # a length pint knows, no DEM export uses
    code, _, err = _run(capsys, sim, "--regions", sim.parent / "regions.toml")
    assert code == 2 and "furlong" in err and "column 'Position X [furlong]'" in err
    r = tmp_path / "r.toml"
    r.write_bytes('# r\u00e9gions\n[[region]]\nname = "1"\n'.encode("cp1252"))
    with pytest.raises(InputError, match="UTF-8") as e:
        P.load_regions(r)
    assert e.value.row == 1
    c = tmp_path / "collisions.csv"
    c.write_bytes(b"time,type,vn,vt,region\n0.1,pw,3,4,1\n0.2,p\x81w,3,4,1\n")
    with pytest.raises(InputError, match="decode"):
        list(P.iter_csv_chunks(c, P.COLLISIONS))
