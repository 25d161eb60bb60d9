"""`pbm run --accuracy TOL` takes its numerics from the work-precision table; named cases and flowsheet files
without numerics run at the converged preset by default (issue 20), ``--numerics thesis`` at Table 6-4's;
explicit options win."""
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


def test_named_case_runs_converged_by_default_and_thesis_on_request(capsys):
    from labreduce.pbm.numerics import CONVERGED

    doc = _run(capsys, "--case", "fb-2", "--no-error-estimate")
    assert (doc["n_classes"], doc["scheme"], doc["grid"], doc["numerics"]) == (
        CONVERGED["n_classes"], "fast", "geometric", "converged")
    doc = _run(capsys, "--case", "fb-2", "--numerics", "thesis", "--no-error-estimate")
    assert (doc["n_classes"], doc["scheme"], doc["dt_s"], doc["grid"]) == (490, "thesis", 0.5, "uniform")


def test_flowsheet_without_numerics_gets_the_converged_preset(tmp_path, capsys):
    from pathlib import Path

    import labreduce.pbm
    from labreduce.pbm.numerics import CONVERGED

    src = Path(labreduce.pbm.__file__).parent / "data" / "cfb_default.toml"
    text = src.read_text()
    # drop the numerics the shipped file sets, keep everything else
    text = re.sub(r"(?m)^\s*(n_classes|dt_s|scheme|edges_um)\s*=.*$", "", text)
    cfg = tmp_path / "no_numerics.toml"
    cfg.write_text(text)
    doc = _run(capsys, "--config", str(cfg), "--no-error-estimate")
    assert (doc["n_classes"], doc["dt_s"], doc["scheme"]) == (CONVERGED["n_classes"], CONVERGED["dt_s"], "fast")
    doc = _run(capsys, "--config", str(cfg), "--classes", "200", "--no-error-estimate")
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
