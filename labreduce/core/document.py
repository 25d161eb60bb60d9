"""The report document model: a report is a list of :class:`Section` of paragraphs, equations, tables and figures.

Results describe themselves in these blocks (``report_sections()``); :mod:`labreduce.reports` renders them to PDF.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd


@dataclass
class Paragraph:
    text: str


@dataclass
class Equation:
    text: str  # plain-text / unicode form, e.g. "R⁻ = m_de / m_f"
    number: str = ""  # thesis number, e.g. "3-6"


@dataclass
class Table:
    caption: str
    df: pd.DataFrame
    col_widths: list[float] | None = None
    # "auto": a table longer than reports.tables.APPENDIX_ROWS rows moves to the appendix; "body" keeps it in
    # place; "appendix" always moves it
    placement: str = "auto"


@dataclass
class Figure:
    caption: str
    fig: Any  # a matplotlib Figure


@dataclass
class Section:
    title: str
    blocks: list = field(default_factory=list)
    # True: always start a page; False: continue the current page when less than 60 % of it is used;
    # None (default): start a page unless less than half of the current one is used
    new_page: bool | None = None
