"""`pbm run --accuracy TOL` takes its numerics from the work-precision table; flowsheet files without numerics
get the 0.5 % setting by default; explicit options win."""
import json
import re

from conftest import run_cli

from labreduce.pbm.grid import choose_grid


def _run(capsys, *args):
    code, out, err = run_cli("pbm", "run", *args, "--days", "0.02", "--json", capsys=capsys)
    assert code == 0, err
    return json.loads(out)


def test_accuracy_chooses_the_table_setting(capsys):
    n, dt, scheme = choose_grid(0.02, metrics="all")
    doc = _run(capsys, "--case", "fb-2", "--accuracy", "0.02")
    assert (doc["n_classes"], doc["dt_s"], doc["scheme"]) == (n, dt, scheme)


def test_named_case_keeps_thesis_numerics_without_accuracy(capsys):
    doc = _run(capsys, "--case", "fb-2")
    assert doc["n_classes"] == 490 and doc["scheme"] == "thesis"


def test_flowsheet_without_numerics_gets_the_half_percent_setting(tmp_path, capsys):
    from pathlib import Path

    import labreduce.pbm
    from labreduce.cli.pbm import DEFAULT_ACCURACY

    src = Path(labreduce.pbm.__file__).parent / "data" / "cfb_default.toml"
    text = src.read_text()
    # drop the numerics the shipped file sets, keep everything else
    text = re.sub(r"(?m)^\s*(n_classes|dt_s|scheme|edges_um)\s*=.*$", "", text)
    cfg = tmp_path / "no_numerics.toml"
    cfg.write_text(text)
    n, dt, scheme = choose_grid(DEFAULT_ACCURACY, metrics="all")
    doc = _run(capsys, "--config", str(cfg))
    assert (doc["n_classes"], doc["dt_s"], doc["scheme"]) == (n, dt, scheme)
    doc = _run(capsys, "--config", str(cfg), "--classes", "200")
    assert doc["n_classes"] == 200  # an explicit option wins


def test_time_series_has_stream_d32_and_d43(capsys, tmp_path):
    """Elutriate and loss streams carry both mean sizes, D[4,3] >= D[3,2] (a moment inequality)."""
    import numpy as np
    import pandas as pd

    code, _, err = run_cli("pbm", "run", "--case", "cfb-3", "--scheme", "fast", "--dt", "600", "--days", "1",
                           "--out", tmp_path, "--no-figures", capsys=capsys)
    assert code == 0, err
    ts = pd.read_csv(tmp_path / "time_series.csv")
    for s in ("elutriate", "loss"):
        d32, d43 = ts[f"{s}_d32_um"].to_numpy(), ts[f"{s}_d43_um"].to_numpy()
        ok = np.isfinite(d32) & np.isfinite(d43)
        assert ok.sum() > 10
        assert np.all(d43[ok] >= d32[ok] * (1 - 1e-12))
