"""PDF reports: the fpdf2 renderer of the report document model, the frame of a kind's report, and checks.

Reductions describe themselves as a list of :class:`Section` (``ReductionResult.report_sections()``; the blocks
are defined in :mod:`labreduce.core.document`). :func:`render_kind_report` (:mod:`labreduce.reports.kind_report`)
frames them: a title page (campaign, materials, date range of the data, labreduce version; the SHA-256 of every
raw file in the appendix), a methods section (the reduction's own methods blocks, an index of every :class:`Equation` used with its
thesis number, and a table of ``result.settings``), the reduction's sections, and a page listing every flag.
:mod:`labreduce.reports.render` lays the blocks out on PDF pages. Wording, section order and logo come from
``templates/report/*.toml`` (:mod:`labreduce.reports.templates`); the campaign summary is written a layer up
(:mod:`labreduce.campaign.report`) from these same pieces.

Numbers: every number printed goes through :func:`fmt_number` (4 significant digits; see
:mod:`labreduce.core.format`). Reductions writing numbers into :class:`Paragraph` text must use it as well, so
the report prints exactly what a test recomputes from the JSON.

This package imports only :mod:`labreduce.core` (and the package version): results from any layer above can be
rendered, and nothing here knows about kinds or campaigns.
"""
from __future__ import annotations

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.format import fmt_interval, fmt_number, fmt_pm, fmt_value
from labreduce.reports.kind_report import (campaign_of, flags_section, format_date_range, key_results,
                                           methods_section, order_sections, render_kind_report, render_result_report,
                                           result_date_range, result_materials, setting_meanings, settings_table)
from labreduce.reports.render import (display_path, fixed_date, new_pdf, render_appendix, render_sections,
                                     title_page)
from labreduce.reports.templates import load_template

__all__ = ["Section", "Paragraph", "Equation", "Table", "Figure", "render_kind_report", "render_result_report",
           "new_pdf", "title_page", "flags_section", "methods_section", "render_sections", "fmt_number",
           "fmt_interval", "fmt_pm", "fmt_value", "load_template", "order_sections", "settings_table",
           "setting_meanings", "result_materials", "result_date_range", "format_date_range", "campaign_of",
           "display_path", "fixed_date", "render_appendix", "key_results"]
