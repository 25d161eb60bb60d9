"""The impact report over the bundled campaign (raw_data/impact), checked as a reader sees the PDF, and
``labreduce report`` end to end."""
import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from labreduce import kinds  # noqa: E402
from labreduce.core.io import dumps_json  # noqa: E402
from labreduce.reports import render_kind_report  # noqa: E402
from labreduce.reports.checks import blank_pages, figure_problems, missing_numbers, pdf_text  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
IMPACT = REPO / "raw_data" / "impact"

pytestmark = pytest.mark.skipif(not IMPACT.is_dir() or "impact" not in kinds.discover(),
                                reason="no bundled impact campaign")


def flat(text: str) -> str:
    return re.sub(r"\s+", "", text)


@pytest.fixture(scope="module")
def impact(tmp_path_factory):
    kind = kinds.get("impact")
    result = kind.reduce(IMPACT)
    out = tmp_path_factory.mktemp("impact")
    pdf = render_kind_report(kind, result, out / "impact_report.pdf", campaign=IMPACT.parent)
    return kind, result, pdf, pdf_text(pdf)


def test_impact_report_has_no_blank_page(impact):
    assert blank_pages(impact[2]) == []


def test_impact_figures_have_axis_labels_with_units(impact):
    _, result, _, text = impact
    figs = result.figures()
    assert figs
    from labreduce.reports.checks import figure_text_problems

    for name, fig in figs.items():
        # figures are embedded as their PNG (drawn once), so labels are checked on the figure, not in PDF text
        assert figure_problems(fig) == [], name
        assert figure_text_problems(fig) == [], name  # nothing below 7 pt
        plt.close(fig)
    assert "names no unit" not in text and "has no label" not in text


def test_impact_report_lists_every_flag(impact):
    _, result, _, text = impact
    assert result.flags, "the bundled impact campaign carries flagged data (non-washed F-CLC)"
    page = flat(text[text.index("Flags, warnings and exclusions\n"):])
    for f in result.flags:
        assert flat(f.kind) in page and flat(f.where) in page and flat(f.message) in page, f


def test_impact_title_page_hashes_every_raw_file(impact):
    from labreduce.core.io import sha256

    _, result, _, text = impact
    first = text.split("page 1")[0]
    assert "listed with their SHA-256 in Table A1 of the appendix" in " ".join(first.split())
    appendix = text[text.rindex("Appendix"):]  # provenance is an appendix table, not 5 pt lines on the cover
    for f in result.files:
        if Path(f).is_file():
            assert sha256(f) in appendix


FITTED = ("slope_m2_J", "slope_se", "slope_ci95", "b_sp", "b_sp_se", "b_sp_ci95", "r2", "v_p0_m_s")


def test_impact_fitted_numbers_printed_with_fmt_number_rounding(impact):
    _, result, _, text = impact
    doc = json.loads(dumps_json(result.to_json()))
    numbers = []
    for fit in doc["fits"]:
        for key in FITTED:
            v = fit[key]
            vals = v if isinstance(v, list) else list(v.values()) if isinstance(v, dict) else [v]
            numbers += [x for x in vals if isinstance(x, float)]
    assert len(numbers) > 20
    assert missing_numbers(text, numbers) == []


def test_impact_report_renders_identically_twice(impact, tmp_path):
    kind, result, pdf, _ = impact
    again = render_kind_report(kind, result, tmp_path / "again.pdf", campaign=IMPACT.parent)
    assert again.read_bytes() == Path(pdf).read_bytes()


def test_cli_report_writes_only_the_pdfs(tmp_path, capsys):
    from labreduce.cli.main import main

    camp = tmp_path / "campaign"
    camp.mkdir()
    (camp / "impact").symlink_to(IMPACT, target_is_directory=True)
    out = tmp_path / "reports"
    assert main(["report", str(camp), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sorted(Path(p).name for p in doc["reports"]) == ["campaign_summary.pdf", "impact_report.pdf"]
    assert sorted(p.name for p in out.iterdir()) == ["campaign_summary.pdf", "impact_report.pdf"]
    summary = pdf_text(out / "campaign_summary.pdf")
    assert "single_particle" in summary  # the impact kernels with their validity ranges
    assert "v_p:" in summary and "m/s" in summary
    assert blank_pages(out / "campaign_summary.pdf") == []


def test_cli_report_refuses_output_inside_the_campaign(tmp_path, capsys):
    from labreduce.cli.main import main

    camp = tmp_path / "campaign"
    (camp / "impact").mkdir(parents=True)
    assert main(["report", str(camp), "--out", str(camp / "impact" / "reports")]) == 2
    assert "would write into an experiment folder" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_run_writes_the_campaign_summary_with_the_exported_kernels(tmp_path):
    from labreduce.campaign.run import run_campaign
    from labreduce.reports import fmt_number

    camp = tmp_path / "campaign"
    camp.mkdir()
    (camp / "impact").symlink_to(IMPACT, target_is_directory=True)
    out = tmp_path / "reports"
    summary = run_campaign(camp, out)
    assert summary["campaign_report"] == "campaign_summary.pdf"  # relative to --out
    pdf = out / summary["campaign_report"]
    assert pdf.is_file()
    assert (out / "impact_report.pdf").is_file()
    text = flat(pdf_text(pdf))
    kernels = json.loads((out / "kernels.json").read_text())["kernels"]
    assert kernels
    for k in kernels:  # the hook's kernels.json, value for value
        for name, p in k["parameters"].items():
            assert flat(f"{name} = {fmt_number(p['value'])}") in text, name
    no_report = run_campaign(camp, tmp_path / "quiet", report=False)
    assert "campaign_report" not in no_report
    assert not (tmp_path / "quiet" / "campaign_summary.pdf").exists()
