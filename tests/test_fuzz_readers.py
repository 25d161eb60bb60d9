"""Property-based tests across the readers and reductions (hypothesis; few examples each, so the file runs fast).

* random corruptions of valid files give :class:`InputError` only (DEM exports, indentation curves, porosimetry and
  EDX sheets, jet weighings);
* random *valid* indentation curves (Oliver-Pharr unloading from known E and H) always reduce;
* reductions are invariant to row order and to the unit chosen in a header (g against mg, g/ml against kg/m^3,
  m against mm, nm against um) for cyclone, jet, porosimetry, EDX, DEM and indentation.

The impact kind has its own in test_workbook_properties.py, the PSD readers in test_psd_bad_input.py.
"""
from __future__ import annotations

import csv
import io
import math
import shutil
from pathlib import Path

import numpy as np
import openpyxl
import pandas as pd
import pytest
from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from conftest import RAW
from labreduce import kinds
from labreduce.core.errors import InputError

FEW = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
               derandomize=True, phases=[Phase.explicit, Phase.generate])
# the cyclone and jet reductions take seconds: two examples, no shrinking (a failure prints its seed)
SLOW = settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
                derandomize=True, phases=[Phase.explicit, Phase.generate])
CORPUS = Path(__file__).resolve().parent / "bad_inputs"

CELLS = st.one_of(st.just(""), st.just("abc"), st.just("-1"), st.just("1e300"), st.just("0"), st.just("nan"),
                  st.just("inf"), st.just("3,5"), st.just("=A1+1"), st.just("\u00b5"),
                  st.floats(-1e4, 1e4, allow_nan=False).map(lambda v: f"{v:.6g}"))


def _outcome(fn):
    """'ok' or 'error' (an InputError with a message); anything else propagates and fails the test."""
    try:
        fn()
    except InputError as e:
        assert str(e)
        return "error"
    return "ok"


def _strip(doc):
    """A result document without what names the input (files, paths) or reports how it was read (flags)."""
    if isinstance(doc, dict):
        return {k: _strip(v) for k, v in doc.items() if k not in ("files", "file", "flags", "path", "folder",
                                                                 "source", "sha256", "row", "rows", "_row")}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def _assert_same(a, b, rel=1e-9, where="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, sorted(set(a) ^ set(b)))
        for k in a:
            _assert_same(a[k], b[k], rel, f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, rel, f"{where}[{i}]")
    elif isinstance(a, float) and isinstance(b, (int, float)):
        assert (math.isnan(a) and math.isnan(b)) or b == pytest.approx(a, rel=rel, abs=1e-300), (where, a, b)
    else:
        assert a == b, (where, a, b)


def _canonical(doc):
    """Lists of records (dicts) sorted by their content, so that documents listing rows in input order compare equal
    whatever the row order was; numbers in the sort key to 6 significant digits (unit round trips differ in ulps)."""
    if isinstance(doc, dict):
        return {k: _canonical(v) for k, v in doc.items()}
    if isinstance(doc, list):
        items = [_canonical(v) for v in doc]
        if items and all(isinstance(v, dict) for v in items):
            items.sort(key=_key)
        return items
    return doc


def _key(v):
    if isinstance(v, dict):
        return "{" + ",".join(f"{k}:{_key(v[k])}" for k in sorted(v)) + "}"
    if isinstance(v, list):
        return "[" + ",".join(_key(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    return repr(v)


def _json(result):
    import json

    from labreduce.core.io import dumps_json

    return _strip(json.loads(dumps_json(result.to_json())))


def _xlsx_to_csv_folder(src: Path, dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    wb = openpyxl.load_workbook(src, data_only=True)
    for ws in wb.worksheets:
        with open(dest / f"{ws.title}.csv", "w", encoding="utf-8", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(
                [["" if v is None else v for v in r] for r in ws.iter_rows(values_only=True)])
    return dest


def _csv(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, dtype=str, keep_default_na=False)


def _write(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False, lineterminator="\n")


def _scale_column(df: pd.DataFrame, old: str, new: str, factor: float) -> pd.DataFrame:
    df = df.copy()
    df[new] = [f"{float(v) * factor!r}" if v != "" else "" for v in df.pop(old)]
    return df


# ------------------------------------------------------------------------------------------------------- cyclone

@pytest.fixture(scope="module")
def cyclone_book(tmp_path_factory):
    return _xlsx_to_csv_folder(RAW / "cyclone" / "velocity_loading_355-400.xlsx",
                               tmp_path_factory.mktemp("cyc") / "book")


@pytest.fixture(scope="module")
def cyclone_reference(cyclone_book):
    return _canonical(_json(kinds.get("cyclone").reduce(cyclone_book)))


@SLOW
@given(seed=st.integers(0, 2**31 - 1))
def test_cyclone_row_order_and_mass_unit(cyclone_book, cyclone_reference, tmp_path_factory, seed):
    """Shuffled pass and condition rows, masses in mg instead of g: the same reduction (records compared as sets)."""
    d = tmp_path_factory.mktemp("cyc_v") / "book"
    shutil.copytree(cyclone_book, d)
    rng = np.random.default_rng(seed)
    for sheet in ("passes", "conditions"):
        df = _csv(d / f"{sheet}.csv")
        df = df.iloc[rng.permutation(len(df))]
        if sheet == "passes":
            for c in [c for c in df.columns if c.startswith("m_") and c.endswith("_g")]:
                df = _scale_column(df, c, c[:-2] + "_mg", 1000.0)
        _write(df, d / f"{sheet}.csv")
    _assert_same(cyclone_reference, _canonical(_json(kinds.get("cyclone").reduce(d))))


# ----------------------------------------------------------------------------------------------------------- jet

@pytest.fixture(scope="module")
def jet_book(tmp_path_factory):
    return _xlsx_to_csv_folder(RAW / "jet" / "EXP1_F-CLC.xlsx", tmp_path_factory.mktemp("jet") / "book")


@pytest.fixture(scope="module")
def jet_reference(jet_book):
    return _canonical(_json(kinds.get("jet").reduce(jet_book)))


@SLOW
@given(seed=st.integers(0, 2**31 - 1), unit=st.sampled_from([("_mg", 1e3), ("_kg", 1e-3)]))
def test_jet_row_order_and_mass_unit(jet_book, jet_reference, tmp_path_factory, seed, unit):
    """Filter masses in mg or kg, fluidisation-curve rows shuffled: the same reduction. Weighings typed out of time
    order are refused with the row named (the corpus case timestamps_out_of_order), so they keep their order."""
    d = tmp_path_factory.mktemp("jet_v") / "book"
    shutil.copytree(jet_book, d)
    rng = np.random.default_rng(seed)
    df = _scale_column(_csv(d / "weighings.csv"), "filter_mass_g", "filter_mass" + unit[0], unit[1])
    _write(df, d / "weighings.csv")
    fc = _csv(d / "fluidisation_curve.csv")
    _write(fc.iloc[rng.permutation(len(fc))], d / "fluidisation_curve.csv")
    # 1e-7: the NLS power-law fit stops at its own tolerance, and g -> mg -> g moves inputs by an ulp
    _assert_same(jet_reference, _canonical(_json(kinds.get("jet").reduce(d))), rel=1e-7)


def _read_jet(d):
    """The jet reader: the workbook schema, then the weighing-log checks (the reduction itself is not run)."""
    from labreduce.kinds.jet.schema import SCHEMA, validate_weighings
    from labreduce.readers.workbook import read_workbook

    validate_weighings(read_workbook(d, SCHEMA)["weighings"])


@FEW
@given(row=st.integers(0, 200), col=st.integers(0, 6), value=CELLS)
def test_jet_cell_corruption_gives_input_error_only(jet_book, tmp_path_factory, row, col, value):
    d = tmp_path_factory.mktemp("jet_c") / "book"
    shutil.copytree(jet_book, d)
    df = _csv(d / "weighings.csv")
    df.iloc[row % len(df), col % len(df.columns)] = value
    _write(df, d / "weighings.csv")
    _outcome(lambda: _read_jet(d))


# --------------------------------------------------------------------------------------- porosimetry and EDX

@FEW
@given(seed=st.integers(0, 2**31 - 1))
def test_porosimetry_row_order_and_density_unit(tmp_path_factory, seed):
    kind = kinds.get("porosimetry")
    src = RAW / "characterisation" / "porosimetry"
    ref = _json(kind.reduce(src))
    d = tmp_path_factory.mktemp("por")
    df = _csv(src / "porosimetry.csv")
    df = df.iloc[np.random.default_rng(seed).permutation(len(df))]
    for c in [c for c in df.columns if c.endswith("_density_g_ml")]:
        df = _scale_column(df, c, c[: -len("_g_ml")] + "_kg_m3", 1000.0)
    _write(df, d / "porosimetry.csv")
    _assert_same(_canonical(ref), _canonical(_json(kind.reduce(d))))


@FEW
@given(seed=st.integers(0, 2**31 - 1))
def test_edx_row_order(tmp_path_factory, seed):
    kind = kinds.get("edx")
    src = RAW / "characterisation" / "edx"
    ref = _json(kind.reduce(src))
    d = tmp_path_factory.mktemp("edx")
    df = _csv(src / "edx.csv")
    _write(df.iloc[np.random.default_rng(seed).permutation(len(df))], d / "edx.csv")
    # spectra are listed in file order; the per-material statistics must not depend on it
    _assert_same(_canonical(ref), _canonical(_json(kind.reduce(d))), rel=1e-9)


@FEW
@given(kind_name=st.sampled_from(["porosimetry", "edx"]), row=st.integers(0, 40), col=st.integers(0, 12),
       value=CELLS)
def test_characterisation_cell_corruption_gives_input_error_only(tmp_path_factory, kind_name, row, col, value):
    src = RAW / "characterisation" / kind_name / f"{kind_name}.csv"
    d = tmp_path_factory.mktemp("chc")
    df = _csv(src)
    df.iloc[row % len(df), col % len(df.columns)] = value
    _write(df, d / src.name)
    _outcome(lambda: kinds.get(kind_name).reduce(d))


# ------------------------------------------------------------------------------------------------------ DEM

DEM_REF = CORPUS / "dem" / "_reference"
DEM_REGIONS = CORPUS / "dem" / "regions.toml"


def _dem(folder):
    return kinds.get("dem").reduce(folder, regions=str(DEM_REGIONS))


@pytest.fixture(scope="module")
def dem_reference():
    return _json(_dem(DEM_REF))


@FEW
@given(file=st.sampled_from(["collisions.csv", "contacts.csv", "particles.csv"]), row=st.integers(0, 99),
       col=st.integers(0, 9), value=CELLS)
def test_dem_cell_corruption_gives_input_error_only(tmp_path_factory, file, row, col, value):
    d = tmp_path_factory.mktemp("dem_c") / "sim"
    shutil.copytree(DEM_REF, d)
    df = _csv(d / file)
    df.iloc[row % len(df), col % len(df.columns)] = value
    _write(df, d / file)
    _outcome(lambda: _dem(d))


@FEW
@given(cut=st.floats(0.0, 1.0), file=st.sampled_from(["collisions.csv", "contacts.csv", "particles.csv",
                                                       "simulation.toml"]))
def test_dem_truncated_file_gives_input_error_only(tmp_path_factory, cut, file):
    d = tmp_path_factory.mktemp("dem_t") / "sim"
    shutil.copytree(DEM_REF, d)
    raw = (d / file).read_bytes()
    (d / file).write_bytes(raw[: int(len(raw) * cut)])
    _outcome(lambda: _dem(d))


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
          derandomize=True)
@given(perm_seed=st.integers(0, 2**31 - 1))
def test_dem_column_order_and_length_unit(dem_reference, tmp_path_factory, perm_seed):
    """Columns in another order and collision positions in mm: the same reduction."""
    d = tmp_path_factory.mktemp("dem_u") / "sim"
    shutil.copytree(DEM_REF, d)
    rng = np.random.default_rng(perm_seed)
    for f in ("collisions.csv", "contacts.csv", "particles.csv"):
        df = _csv(d / f)
        if f == "collisions.csv":
            for axis in "XYZ":
                df = _scale_column(df, f"Position {axis} [m]", f"Position {axis} [mm]", 1000.0)
        _write(df[list(rng.permutation(df.columns))], d / f)
    _assert_same(dem_reference, _json(_dem(d)), rel=1e-7)


# ----------------------------------------------------------------------------------------------- indentation

def _op_curve(E_GPa: float, H_GPa: float, p_max_mN: float, n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A loading/unloading curve consistent with Oliver-Pharr (Berkovich, A = 24.5 h_c^2, eps = 0.75, m = 1.5):
    h_max from H and P_max, stiffness from E_r, unloading P = P_max ((h - h_f)/(h_max - h_f))^m."""
    nu, E_i, nu_i = 0.25, 1141.0, 0.07
    E_r = 1.0 / ((1 - nu**2) / E_GPa + (1 - nu_i**2) / E_i) * 1e9
    P = p_max_mN * 1e-3
    A = P / (H_GPa * 1e9)
    h_c = math.sqrt(A / 24.5)
    S = 2.0 / math.sqrt(math.pi) * E_r * math.sqrt(A)
    m = 1.5
    h_max = h_c + 0.75 * P / S
    h_f = h_max - m * P / S
    h_load = np.linspace(0.0, h_max, n)
    p_load = P * (h_load / h_max) ** 2
    h_un = np.linspace(h_max, h_f, n)[1:]
    p_un = P * ((h_un - h_f) / (h_max - h_f)) ** m
    return np.concatenate([h_load, h_un]), np.concatenate([p_load, p_un])


def _curve_text(h_m, p_N, depth_unit="nm", load_unit="mN", p_max_mN=25.0) -> str:
    f_h = {"nm": 1e9, "um": 1e6}[depth_unit]
    f_p = {"mN": 1e3, "uN": 1e6}[load_unit]
    t = np.arange(h_m.size) * 0.1
    head = ["material: X-CLC", "indent: X-CLC-25mN-01", f"max_load: {p_max_mN:g} mN",
            f"Depth ({depth_unit}),Load ({load_unit}),Time (s)"]
    return "\n".join(head + [f"{h * f_h:.9g},{p * f_p:.9g},{ti:.2f}" for h, p, ti in zip(h_m, p_N, t)]) + "\n"


@FEW
@given(E=st.floats(20.0, 300.0), H=st.floats(1.0, 15.0), units=st.sampled_from([("nm", "mN"), ("um", "uN"),
                                                                                ("um", "mN")]))
def test_indentation_valid_curves_reduce_and_units_do_not_matter(tmp_path_factory, E, H, units):
    """Random valid curves always reduce; the same curve in nm/mN and in another unit pair gives the same E, H."""
    kind = kinds.get("indentation")
    h, p = _op_curve(E, H, 25.0)
    a = tmp_path_factory.mktemp("ind_a")
    (a / "X-CLC-25mN-01.csv").write_text(_curve_text(h, p), encoding="utf-8")
    b = tmp_path_factory.mktemp("ind_b")
    (b / "X-CLC-25mN-01.csv").write_text(_curve_text(h, p, *units), encoding="utf-8")
    ra, rb = _json(kind.reduce(a)), _json(kind.reduce(b))
    _assert_same(ra, rb, rel=1e-6)


@FEW
@given(row=st.integers(0, 150), col=st.integers(0, 2), value=CELLS)
def test_indentation_cell_corruption_gives_input_error_only(tmp_path_factory, row, col, value):
    src = RAW / "characterisation" / "indentation" / "F-CLC" / "F-CLC-25mN-01.csv"
    lines = src.read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("Depth"))
    body = lines[k + 1:]
    cells = next(csv.reader(io.StringIO(body[row % len(body)])))
    cells[col] = value
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(cells)
    body[row % len(body)] = buf.getvalue()
    d = tmp_path_factory.mktemp("ind_c")
    (d / src.name).write_text("\n".join(lines[: k + 1] + body) + "\n", encoding="utf-8")
    _outcome(lambda: kinds.get("indentation").reduce(d))
