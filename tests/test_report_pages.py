"""Automatic page checks (issue 19): every page rendered with pypdfium2 fails on text below 6 pt, characters
outside the page, or a number or unit broken across lines; figures are checked at the matplotlib level (axis
labels with units, text at least 7 pt as printed).

A small synthetic report exercises the table engine (a 20-column table of numbers with units, float noise, a
long per-run listing); the checker itself is shown to fail on a page built with each defect. The bundled example
PDFs (``reports/examples``) are checked once per session.
"""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from labreduce.campaign.demo import DEMO_KIND, DemoResult, demo_result  # noqa: E402
from labreduce.core.document import Section, Table  # noqa: E402
from labreduce.reports import new_pdf, render_kind_report  # noqa: E402
from labreduce.reports.checks import (figure_problems, figure_text_problems, page_problems,  # noqa: E402
                                      pdf_text)

REPO = Path(__file__).resolve().parents[1]


def wide_table() -> pd.DataFrame:
    rng = np.random.default_rng(3)
    cols = {"region": [f"region {i}" for i in range(6)]}
    for j in range(19):
        cols[f"v_{j} [m s⁻¹]" if j % 3 == 0 else f"collision frequency {j} [1/s]"] = rng.uniform(1e-4, 9e-4, 6)
    df = pd.DataFrame(cols)
    df.iloc[2, 1] = -1.102e-13  # float noise beside numbers of order 10⁻⁴
    return df


class TableDemo(DemoResult):
    def report_sections(self):
        runs = pd.DataFrame({"run": [f"F-{i:03d}" for i in range(60)], "v [m s⁻¹]": np.linspace(5, 30, 60),
                             "R [-]": np.linspace(1e-4, 8.101e-4, 60)})
        return super().report_sections() + [Section("Wide and long tables", [
            Table("Twenty columns of regional DEM statistics", wide_table()),
            Table("Every run", runs),
            # the report's own proportions leave a number column too narrow: it still gets its number's width
            Table("Given proportions", pd.DataFrame({"criterion": ["d) h_bed < 2 d_bed (slugging, Yang 2003)"],
                                                     "value": [8.101e-4], "limit": [6.285e-4]}),
                  col_widths=[150, 5, 5])])]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    base = demo_result()
    res = TableDemo(kind="demo", x=base.x, y=base.y, fit=base.fit)
    path = render_kind_report(DEMO_KIND, res, tmp_path_factory.mktemp("pages") / "demo_report.pdf")
    return res, path, pdf_text(path)


def test_every_page_of_a_table_heavy_report_passes_the_page_checks(report):
    _, path, _ = report
    assert page_problems(path) == []


def test_wide_tables_split_into_column_groups_and_long_listings_go_to_the_appendix(report):
    _, _, text = report
    assert "column group 1 of" in text and "column group 2 of" in text
    body, appendix = text[:text.rindex("Appendix")], text[text.rindex("Appendix"):]
    assert "in the appendix: Every run (60 rows)" in body.replace("\n", " ")
    assert "F-059" in appendix and "F-059" not in body


def test_float_noise_prints_as_zero_and_numbers_stay_whole(report):
    _, _, text = report
    assert "10⁻¹³" not in text
    assert "8.101×10⁻⁴" in text  # the last run's R, one token on one line
    assert "8.101×10⁻⁴ 6.285×10⁻⁴" in text  # the narrow given column widened to its number


def test_figures_have_axis_labels_and_readable_text_at_the_matplotlib_level(report):
    res, _, _ = report
    for name, fig in res.figures().items():
        assert figure_problems(fig) == [], name
        assert figure_text_problems(fig) == [], name
        plt.close(fig)


def test_the_checks_fail_on_each_defect(tmp_path):
    pdf = new_pdf("bad")
    pdf.add_page()
    pdf.set_font("dejavu", "", 5)
    pdf.cell(0, 5, "five-point text")
    pdf.ln(8)
    pdf.set_font("dejavu", "", 9)
    pdf.multi_cell(12, 5, "x 6.798×1\n0⁻⁴")  # a number broken across lines
    pdf.text(pdf.w + 5, 50, "gone")  # outside the page
    pdf.output(str(tmp_path / "bad.pdf"))
    problems = " | ".join(page_problems(tmp_path / "bad.pdf"))
    assert "text at 5 pt" in problems
    assert "broken across lines" in problems
    assert "outside the page" in problems


def test_a_figure_with_small_text_or_no_label_is_caught():
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot([1, 2], [3, 4], label="series")
    ax.legend(fontsize=5)
    ax.set_xlabel("v [m s⁻¹]")
    assert figure_problems(fig) == ["axes 1: y axis has no label"]
    assert figure_text_problems(fig)[0].startswith("text 'series' printed at 5 pt")
    # a figure printed at half its size halves its text
    assert figure_text_problems(fig, scale=0.5) != []
    plt.close(fig)


EXAMPLES = sorted((REPO / "reports" / "examples").glob("*.pdf"))


@pytest.mark.parametrize("pdf", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_bundled_example_reports_pass_the_page_checks(pdf):
    assert page_problems(pdf) == []
