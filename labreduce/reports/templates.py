"""Report wording and structure from template files, so a lab changes text, section order and logo without code.

Where the templates live (first found wins):

1. the ``templates=`` argument of the renderers / ``labreduce report --templates DIR``;
2. the ``LABREDUCE_TEMPLATES`` environment variable;
3. ``templates/`` of the source checkout (beside the ``labreduce`` package).

Inside that folder, ``report/common.toml`` holds the wording shared by every report (title page, methods frame,
flags page, footer, logo), ``report/<kind>.toml`` the wording of one experiment type (it overrides ``common``
key by key), and ``report/summary.toml`` the campaign summary. Every key has a built-in default
(:data:`DEFAULTS`), so a template file only needs the keys it changes. Text may hold placeholders such as
``{campaign}``, ``{kind_title}``, ``{n_files}``, ``{version}``; an unknown placeholder is left as written.

A kind template may set

``title``
    the report title;
``intro``
    a paragraph on the title page;
``order``
    the section order: section titles (or ``fnmatch`` patterns such as ``"Fit*"``) of the reduction's sections,
    plus the reserved names ``"methods"`` (the methods frame), ``"flags"`` (the flags page) and ``"*"`` (every
    section not named elsewhere, in the reduction's order);
``omit``
    section titles (or patterns) to leave out;
``[sections."<title>"]``
    ``intro`` (a paragraph put first in that section) and ``title`` (a new heading);
``[settings]``
    ``<setting name> = "what it means"``, the meaning column of the methods' settings table.
"""
from __future__ import annotations

import copy
import os
import tomllib
from pathlib import Path

from labreduce.core.errors import InputError

DEFAULTS: dict = {
    "document": {
        "organisation": "",
        "logo": "",  # path relative to the templates folder, e.g. "report/logo.svg"; empty: no logo
        "logo_width_mm": 30,
        "footer": "labreduce {version} · {title} · page {page}",
    },
    "title_page": {
        "title": "labreduce report: {kind_title}",
        "subtitle": "Campaign {campaign}  ·  experiment folder {folder}/  ·  {n_files} raw file(s)",
        "lines": [
            "Materials: {materials}",
            "Data recorded: {date_range}",
            "labreduce version {version}",
        ],
        "intro": "",
        "files_heading": "Raw files (SHA-256)",
    },
    "methods": {
        "title": "Methods",
        "intro": "The numbers in this report were reduced by labreduce {version} from the raw files listed on the "
                 "title page. The equations below carry their numbers in the thesis; the settings table lists "
                 "every choice made for this reduction.",
        "equations_caption": "Equations used (thesis numbers)",
        "settings_caption": "Settings chosen for this reduction",
        "no_settings": "The reduction ran with its default settings; none was changed.",
    },
    "flags": {
        "title": "Flags, warnings and exclusions",
        "none": "No flag, warning or exclusion was raised.",
        "intro": "{n_flags} flag(s) were raised while reducing these data; each is listed with the record it "
                 "concerns and why.",
        "caption": "Every flag, warning and exclusion",
    },
    "numbers": {
        "note": "Numbers are rounded to 4 significant digits; 95 % intervals are given as [low, high].",
    },
    "order": ["methods", "*", "flags"],
    "omit": [],
    "sections": {},
    "settings": {},
    "title": "",
    "intro": "",
}

SUMMARY_DEFAULTS: dict = {
    "title_page": {
        "title": "labreduce campaign summary: {campaign}",
        "subtitle": "{n_kinds} experiment type(s)  ·  {n_files} raw file(s)  ·  {n_flags} flag(s)",
        "intro": "Every experiment's headline numbers in one table (general statistics), the attrition kernels "
                 "exported with their validity ranges, and every flag raised. The per-type reports give the "
                 "details.",
    },
    "experiments": {
        "title": "Experiments in this campaign",
        "caption": "Experiment types reduced",
    },
    "statistics": {
        "title": "General statistics",
        "intro": "Every experiment's headline numbers in one table, from each reduction's summary rows: one line "
                 "per quantity, with the conditions it applies to and its 95 % interval where the reduction gives "
                 "one.",
        "caption": "General statistics across all experiments",
        "none": "No reduction reported summary rows.",
        "max_columns": 10,
    },
    "kernels": {
        "title": "Attrition kernels",
        "intro": "The kernels exported from this campaign, with their fitted parameters (± standard error where "
                 "known) and the ranges of the data they were fitted on; outside these ranges a kernel is an "
                 "extrapolation.",
        "caption": "Exported kernels and validity ranges",
        "none": "No kernel was exported from this campaign.",
    },
    "flags": {
        "title": "Flags across the campaign",
        "none": "No flag, warning or exclusion was raised in this campaign.",
        "intro": "{n_flags} flag(s) were raised; each is listed with its experiment type, the record it concerns "
                 "and why.",
        "caption": "Every flag, warning and exclusion of the campaign",
    },
}


def templates_dir(templates: str | Path | None = None) -> Path | None:
    """The templates folder in use, or None when only the built-in defaults apply."""
    if templates:
        return Path(templates)
    env = os.environ.get("LABREDUCE_TEMPLATES")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[2] / "templates"
    return here if here.is_dir() else None


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"report template is not valid TOML: {e}", file=path) from None


def load_template(kind: str | None = None, templates: str | Path | None = None) -> dict:
    """The merged report template of ``kind`` (``None``: common only; ``"summary"``: the campaign summary)."""
    d = templates_dir(templates)

    def layer(doc, name):
        if d is not None and name and (d / "report" / f"{name}.toml").is_file():
            return _merge(doc, _read_toml(d / "report" / f"{name}.toml"))
        return doc

    # precedence, lowest first: built-in defaults, common.toml, (summary defaults), the kind's own file
    doc = layer(copy.deepcopy(DEFAULTS), "common")
    if kind == "summary":
        doc = _merge(doc, SUMMARY_DEFAULTS)
    doc = layer(doc, kind)
    doc["_dir"] = str(d) if d is not None else ""
    return doc


class _Keep(dict):
    def __missing__(self, key):
        return "{" + key + "}"


def fill(text: str, **values) -> str:
    """Replace ``{placeholders}`` in template text; unknown ones stay as written."""
    try:
        return str(text).format_map(_Keep(values))
    except (ValueError, IndexError, AttributeError):  # a stray brace in a lab's wording: print it as is
        return str(text)


def logo_path(template: dict) -> Path | None:
    logo = template.get("document", {}).get("logo") or ""
    if not logo or not template.get("_dir"):
        return None
    p = Path(template["_dir"]) / logo
    return p if p.is_file() else None
