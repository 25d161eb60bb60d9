"""The report renderer checked as a reader sees the PDF: text extracted with pypdf, pages rendered with pypdfium2.

Built on the self-contained demo reduction (labreduce.campaign.demo), so these tests do not depend on the
experiment reductions written elsewhere.
"""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from labreduce.core.errors import Flag  # noqa: E402
from labreduce.core.io import dumps_json, sha256  # noqa: E402
from labreduce.reports import Paragraph, Section, fmt_value, render_kind_report  # noqa: E402
from labreduce.campaign.report import render_campaign_report, statistics_frame  # noqa: E402
from labreduce.reports.checks import (blank_pages, figure_problems, json_numbers, missing_numbers,  # noqa: E402
                                      pdf_text)
from labreduce.campaign.demo import DEMO_KIND, DemoResult, demo_result  # noqa: E402
from labreduce.reports.templates import DEFAULTS, SUMMARY_DEFAULTS, load_template  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def flat(text: str) -> str:
    """Whitespace-insensitive text (table cells and justified paragraphs wrap and pad)."""
    return re.sub(r"\s+", "", text)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    d = root / "raw" / "demo"
    d.mkdir(parents=True)
    files = []
    for i in range(2):
        f = d / f"tests_{i}.csv"
        f.write_text(f"X,R\n{i},0.1\n")
        files.append(f)
    return root / "raw", files


@pytest.fixture(scope="module")
def rendered(campaign, tmp_path_factory):
    camp, files = campaign
    res = demo_result(files, dates=("2019-03-01", "2019-04-12"))
    pdf = render_kind_report(DEMO_KIND, res, tmp_path_factory.mktemp("out") / "demo_report.pdf")
    return res, pdf, pdf_text(pdf)


def test_every_fitted_number_of_the_json_is_printed_with_fmt_number_rounding(rendered):
    res, _, text = rendered
    doc = json.loads(dumps_json(res.to_json()))
    fitted = {k: v for k, v in doc["fit"].items() if k != "covariance"}  # the covariance is not printed
    numbers = json_numbers({"fit": fitted}, under=("fit",))
    assert len(numbers) >= 7  # slope, se, ci (2), intercept, se, ci (2), r2
    assert missing_numbers(text, numbers) == []


def test_no_page_is_blank_and_a_blank_page_is_detected(rendered, tmp_path):
    _, pdf, _ = rendered
    assert blank_pages(pdf) == []
    from labreduce.reports import new_pdf

    doc = new_pdf("blank")
    doc.add_page()  # nothing but the footer
    doc.output(str(tmp_path / "blank.pdf"))
    assert blank_pages(tmp_path / "blank.pdf") == [1]


def test_figures_have_axis_labels_with_units_and_are_drawn_once_as_the_png(rendered):
    res, pdf, text = rendered
    from pypdf import PdfReader

    from labreduce.core.io import figure_png, png_size

    for name, fig in res.figures().items():
        assert figure_problems(fig) == [], name
        w, h = png_size(figure_png(fig))
        # the page shows the figure's own pixels (the PNG written beside the report), not a second drawing
        images = [im for page in PdfReader(str(pdf)).pages for im in page.images]
        assert any(im.image.size == (w, h) for im in images), name
        plt.close(fig)
    assert "names no unit" not in text and "has no label" not in text


def test_a_figure_without_units_is_listed_on_the_flags_page(tmp_path):
    res = demo_result(axis_labels=("impact energy", "extent of breakage"))
    problems = figure_problems(res.figures()["breakability"])
    assert len(problems) == 2
    text = pdf_text(render_kind_report(DEMO_KIND, res, tmp_path / "r.pdf"))
    flags_page = text[text.index("Flags, warning"):]
    assert "x axis label 'impact energy' names no unit" in flags_page
    assert "y axis label 'extent of breakage' names no unit" in flags_page


def test_figure_check_exempts_categorical_axes_and_needs_a_label():
    fig, ax = plt.subplots()
    ax.bar(["cone", "barrel", "vortex finder"], [1, 2, 3])
    ax.set_ylabel("R_k [-]")
    assert figure_problems(fig) == []
    ax.set_ylabel("R_k")
    assert figure_problems(fig) == ["axes 1: y axis label 'R_k' names no unit ([unit] or [-])"]
    fig2, ax2 = plt.subplots()
    ax2.plot([1, 2], [3, 4])
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("R (CFD-DEM, Eq 4-44)")  # parentheses that are not a unit
    assert figure_problems(fig2) == ["axes 1: y axis label 'R (CFD-DEM, Eq 4-44)' names no unit ([unit] or [-])"]
    plt.close(fig)
    plt.close(fig2)


def test_every_flag_is_listed(campaign, tmp_path):
    _, files = campaign
    flags = [Flag("excluded", f"test {i}", f"reason number {i}: above R′", "info") for i in range(25)]
    flags.append(Flag("fragmentation", "run F-355", "R = 0.41 > R′ = 0.39", "error"))
    res = demo_result(files, flags=flags)
    text = flat(pdf_text(render_kind_report(DEMO_KIND, res, tmp_path / "r.pdf")))
    for f in flags:
        assert flat(f.where) in text and flat(f.message) in text, f
    assert flat("26 flag(s) were raised") in text


def test_title_page_names_campaign_materials_dates_version_and_every_raw_file_hash(rendered, campaign):
    res, pdf, text = rendered
    camp, files = campaign
    first = text.split("page 1")[0]
    assert f"Campaign {camp.name}" in first
    assert "Materials: demo material" in first
    assert "2019-03-01 to 2019-04-12" in first
    from labreduce import __version__

    assert f"labreduce version {__version__}" in first
    assert "2 file(s), listed with their SHA-256 in Table A1 of the appendix" in flat(first) or \
        flat("2 file(s), listed with their SHA-256 in Table A1 of the appendix") in flat(first)
    appendix = flat(text[text.rindex("Appendix"):])
    for f in files:
        # path relative to the campaign's parent: the same text on every machine; hashes in the appendix table
        assert flat(f"{camp.name}/demo/{f.name}") in appendix and sha256(f) in appendix


def test_methods_frame_lists_equations_with_thesis_numbers_and_every_setting(rendered):
    res, _, text = rendered
    methods = text[text.index("Methods"):text.index("Breakability fit\n")]
    assert "(3-13)" in methods  # the reduction's own methods block
    assert "Eq 3-14" in methods  # indexed from a later section
    for k, v in res.settings.items():
        assert re.search(rf"{re.escape(k)}\s+{re.escape(fmt_value(v))}", methods), k


def test_templates_change_wording_order_and_omit_without_code(tmp_path, campaign):
    _, files = campaign
    tpl = tmp_path / "tpl" / "report"
    tpl.mkdir(parents=True)
    (tpl / "common.toml").write_text('[methods]\ntitle = "How we did it"\n[flags]\ntitle = "Things to know"\n',
                                     encoding="utf-8")
    (tpl / "demo.toml").write_text(
        'title = "Attrition of {materials}"\n'
        'order = ["Transition*", "methods", "*", "flags"]\n'
        'omit = ["Breakability*"]\n'
        '[sections."Transition velocity"]\nintro = "A lab-written paragraph {unknown_placeholder}."\n'
        '[settings]\nthreshold = "steady-state window, fraction of the mean"\n', encoding="utf-8")
    text = pdf_text(render_kind_report(DEMO_KIND, demo_result(files), tmp_path / "r.pdf",
                                       templates=tmp_path / "tpl"))
    assert "Attrition of demo material" in text
    assert "Breakability fit" not in text
    heads = [h for h in ("Transition velocity", "How we did it", "Things to know") if h in text]
    assert heads == ["Transition velocity", "How we did it", "Things to know"]
    assert text.index("Transition velocity") < text.index("How we did it") < text.index("Things to know")
    assert "A lab-written paragraph {unknown_placeholder}." in text
    assert "steady-state window, fraction of the mean" in text


def test_shipped_templates_only_use_known_keys():
    """A typo in templates/report/*.toml would silently do nothing: every key must exist in the defaults."""
    import tomllib

    free = {"sections", "settings"}
    known = {**DEFAULTS, **SUMMARY_DEFAULTS}
    files = sorted((REPO / "templates" / "report").glob("*.toml"))
    assert {"common.toml", "summary.toml"} <= {f.name for f in files}
    for f in files:
        doc = tomllib.loads(f.read_text(encoding="utf-8"))
        base = {**DEFAULTS, **SUMMARY_DEFAULTS} if f.name == "summary.toml" else DEFAULTS
        for k, v in doc.items():
            assert k in known, f"{f.name}: unknown key {k}"
            if isinstance(v, dict) and k not in free:
                unknown = set(v) - set(base.get(k, {})) - set(SUMMARY_DEFAULTS.get(k, {}))
                assert not unknown, f"{f.name}: unknown keys {unknown} in [{k}]"
    assert load_template("summary")["title_page"]["title"].startswith("labreduce campaign summary")


RENDER_SCRIPT = """
import sys
from pathlib import Path
from labreduce.reports import render_kind_report
from labreduce.campaign.demo import DEMO_KIND, demo_result
res = demo_result([Path(p) for p in sys.argv[2:]], dates=("2019-03-01", "2019-04-12"))
render_kind_report(DEMO_KIND, res, Path(sys.argv[1]))
"""


def _render_in_subprocess(dest: Path, files, seed: str, epoch: str | None = None) -> bytes:
    env = {**os.environ, "PYTHONHASHSEED": seed, "MPLBACKEND": "Agg"}
    env.pop("SOURCE_DATE_EPOCH", None)
    if epoch:
        env["SOURCE_DATE_EPOCH"] = epoch
    subprocess.run([sys.executable, "-c", RENDER_SCRIPT, str(dest), *map(str, files)], check=True, env=env,
                   cwd=REPO, capture_output=True)
    return dest.read_bytes()


def test_same_inputs_give_byte_identical_pdfs(tmp_path, campaign):
    _, files = campaign
    a = _render_in_subprocess(tmp_path / "a.pdf", files, "1")
    b = _render_in_subprocess(tmp_path / "b.pdf", files, "2")  # other hash seed: no set/dict-order leaks
    assert a == b
    c = _render_in_subprocess(tmp_path / "c.pdf", files, "1", epoch="1700000000")
    assert c != a  # SOURCE_DATE_EPOCH is the creation date
    from pypdf import PdfReader

    assert PdfReader(str(tmp_path / "c.pdf")).metadata["/CreationDate"].startswith("D:20231114")
    assert PdfReader(str(tmp_path / "a.pdf")).metadata["/CreationDate"].startswith("D:20200101")
    assert pdf_text(tmp_path / "c.pdf") == pdf_text(tmp_path / "a.pdf")


def test_campaign_summary_tables_kernels_and_flags(tmp_path, campaign):
    camp, files = campaign
    r1 = demo_result(files[:1], material="F-CLC", seed=1)
    r2 = demo_result(files[1:], material="E-CLC", seed=2, slope=1.1e-4,
                     flags=[Flag("steady_window", "run 4", "no steady window within 15 % of the mean")])
    results = [(DEMO_KIND, r1), (DEMO_KIND, r2)]
    df = statistics_frame(results)
    assert list(df["material"]) == ["F-CLC", "E-CLC"]
    pdf = render_campaign_report(camp, results, tmp_path / "campaign_summary.pdf",
                                 kernels=r1.kernels() + r2.kernels())
    text = pdf_text(pdf)
    assert blank_pages(pdf) == []
    stats = text[text.index("General statistics across"):text.index("Attrition kernels")]
    for r in (r1, r2):
        row = r.summary_rows()[0]
        assert missing_numbers(stats, [row["value"], row["ci95_lo"], row["ci95_hi"]]) == []
    kern = flat(text[text.index("Exported kernels"):])
    for r in (r1, r2):
        k = r.kernels()[0]
        p = k["parameters"]["alpha_H_Kc2"]
        from labreduce.reports import fmt_number

        assert flat(f"alpha_H_Kc2 = {fmt_number(p['value'])} ± {fmt_number(p['stderr'])}") in kern
        v = k["validity"]["X"]
        assert flat(f"X: {fmt_number(v['min'])} to {fmt_number(v['max'])} J/m²") in kern  # one unit notation
    fl = flat(text[text.index("Flags across the campaign"):])
    for _, r in results:
        for f in r.flags:
            assert flat(f.message) in fl
    assert flat(f"{len(r1.flags) + len(r2.flags)} flag(s) were raised") in fl


def test_kernels_json_written_by_the_kernel_hook_is_preferred(tmp_path, campaign):
    from labreduce.campaign.report import load_kernels

    camp, files = campaign
    r = demo_result(files)
    (tmp_path / "kernels.json").write_text(json.dumps({"kernels": [{"type": "jet", "material": "X",
                                                                    "parameters": {}}]}))
    assert [k["type"] for k in load_kernels(tmp_path, [(DEMO_KIND, r)])] == ["jet"]
    assert [k["type"] for k in load_kernels(tmp_path / "none", [(DEMO_KIND, r)])] == ["single_particle"]


def test_sections_unknown_block_is_an_error(tmp_path):
    class Odd(DemoResult):
        def report_sections(self):
            return [Section("Odd", [Paragraph("fine"), object()])]

    base = demo_result()
    odd = Odd(kind="demo", x=base.x, y=base.y, fit=base.fit)
    with pytest.raises(TypeError, match="unknown report block"):
        render_kind_report(DEMO_KIND, odd, tmp_path / "odd.pdf")
    assert not (tmp_path / "odd.pdf").exists()  # atomic: no partial file


def test_statistics_table_is_long_form_across_wide_and_long_summary_rows():
    """Rows in the quantity/value form give one line; wide rows give one line per field with the unit read from
    the header suffix; ids of the row go to `condition`."""
    from labreduce.kinds import ExperimentKind

    class Wide(DemoResult):
        def summary_rows(self):
            return [{"material": "E-CLC", "sample": "S1", "n": 3, "E_GPa": 41.39, "porosity": 0.24,
                     "envelope_density_kg_m3": 3000.0, "skipped": None}]

    base = demo_result()
    wide = Wide(kind="wide", x=base.x, y=base.y, fit=base.fit)
    df = statistics_frame([(DEMO_KIND, base), (ExperimentKind("wide", "Wide", reduce=None), wide)])
    assert list(df.columns) == ["experiment", "material", "condition", "n", "quantity", "value", "unit",
                                "95 % interval"]
    long = df[df["experiment"] == "demo"].iloc[0]
    assert long["quantity"] == "αH/K_c²" and long["unit"] == "m²/J"  # pint's pretty format
    lo, hi = base.fit["slope_ci95"]
    from labreduce.reports import fmt_interval

    assert long["95 % interval"] == fmt_interval(lo, hi)
    w = df[df["experiment"] == "wide"].set_index("quantity")
    assert set(w.index) == {"E", "porosity", "envelope density"}  # None fields are left out; labels, not keys
    assert w.loc["E", "unit"] == "GPa" and w.loc["envelope density", "unit"] == "kg/m³"
    assert w.loc["porosity", "unit"] == "-" and w.loc["E", "condition"] == "S1" and w.loc["E", "n"] == 3


def test_render_result_report_for_results_that_are_not_experiment_kinds(tmp_path):
    from labreduce.reports import render_result_report

    res = demo_result()
    pdf = render_result_report(res, tmp_path / "pbm.pdf", name="pbm", title="Population balance run")
    text = pdf_text(pdf)
    assert "labreduce report: Population balance run" in text
    assert missing_numbers(text, [res.fit["slope"], res.fit["r2"]]) == []


def test_demo_previews_a_template_change(tmp_path, capsys):
    from labreduce.campaign.demo import main

    tpl = tmp_path / "tpl" / "report"
    tpl.mkdir(parents=True)
    (tpl / "common.toml").write_text('[document]\norganisation = "Particle Lab, Example University"\n',
                                     encoding="utf-8")
    assert main([str(tmp_path / "out"), "--templates", str(tmp_path / "tpl")]) == 0
    for name in ("demo_report.pdf", "campaign_summary.pdf"):
        text = pdf_text(tmp_path / "out" / name)
        assert "Particle Lab, Example University" in text.split("page 1")[0]
        assert blank_pages(tmp_path / "out" / name) == []
