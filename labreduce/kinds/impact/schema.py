"""Impact workbook schema and reading: the sheets of ``labreduce template impact`` and their DataFrames.

Reading checks every cell against :data:`SCHEMA` (file, sheet, row and column in each error), pools the workbooks
of a folder, parses sheet 'settings', and takes the envelope density of a material missing from sheet 'materials'
from the campaign's characterisation/ folder.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.modelselect import SELECTION_DEFAULTS, selection_policy
from labreduce.kinds.materials import load_materials
from labreduce.kinds.sieving import feed_cut_columns
from labreduce.readers.workbook import (Column, Sheet, WorkbookSchema, check_recovery, find_workbooks,
                                        read_workbook)

INSTRUCTIONS = """
One row per test in sheet 'runs'. Masses in grams as weighed: m_feed_g fed, m_mother_g retained on the cut-off
sieve, m_debris_g passing it. A header may carry another unit of the same kind (m_feed_mg): it is converted.
tester: SPIT (give velocity_m_s) or SIT (Scirocco: give pressure_barg; the velocity is interpolated in sheet
sit_calibration, per feed cut). angle_deg is the angle to the target plane (90 = normal, the default).
impact_no is the repeat count of fatigue series (default 1; only first impacts enter the breakability fit).
cutoff_um may be blank: it is then two sieves below feed_lo_um in the sieve series (ISO 565 R20 and R40/3).
Sheet 'materials' gives each material's envelope density. Optional sheet 'sieve_analysis' holds full post-test
sievings (sieve_um = 0 for the pan) for Schumann plots. Optional sheet 'settings' (setting, value) overrides
balance_resolution_g (default 1e-4), representative_size (geometric|arithmetic), r_definition (R|R_minus|R_plus|
R_star), fit_inclined (true|false).
Each sheet may also be given as <sheet>.csv in a folder. Reduce with: labreduce reduce impact PATH
"""

#: an impact test collects the mother particles and the debris of the whole feed (thesis losses are a few per
#: cent): a larger loss is a unit or typing mistake, not a measurement
MAX_LOSS_FRACTION = 0.5
#: the smallest impact angle to the target plane: below it the particle grazes the plate (thesis angles 30-90°)
MIN_ANGLE_DEG = 5.0
#: physical ceilings: no solid is denser than osmium (22.6 g/cm³); an attrition test stays far below 1 km/s
MAX_DENSITY_KG_M3 = 25_000.0
MAX_VELOCITY_M_S = 1_000.0

SCHEMA = WorkbookSchema(
    kind="impact",
    instructions=INSTRUCTIONS,
    sheets=(
        Sheet("runs", (
            Column("run_id", kind="str", description="unique test identifier"),
            Column("material", kind="str", description="material name, as in sheet 'materials'"),
            Column("washed", kind="bool", description="true if washed by wet sieving before the test"),
            Column("tester", kind="str", choices=("SPIT", "SIT"), description="SPIT or SIT (Scirocco)"),
            *feed_cut_columns(),
            Column("velocity", "m_s", min=0, min_exclusive=True, max=MAX_VELOCITY_M_S, blank_ok=True, required=False, default=np.nan,
                   description="impact velocity (SPIT)"),
            Column("pressure", "barg", min=0, blank_ok=True, required=False, default=np.nan,
                   description="nozzle pressure (SIT)"),
            Column("angle", "deg", min=MIN_ANGLE_DEG, max=90, default=90.0, required=False,
                   description="impact angle to the target plane, 90 = normal"),
            Column("impact_no", kind="int", min=1, default=1, required=False,
                   description="repeat count in a fatigue series"),
            Column("m_feed", "g", min=0, min_exclusive=True, description="feed mass"),
            Column("m_mother", "g", min=0, description="mass retained on the cut-off sieve"),
            Column("m_debris", "g", min=0, description="mass passing the cut-off sieve"),
        ), unique=("run_id",), description="one row per test",
            example_rows=({"run_id": "F-W-355-v08", "material": "F-CLC", "washed": True, "tester": "SPIT",
                           "feed_lo_um": 355, "feed_hi_um": 400, "velocity_m_s": 8, "angle_deg": 90, "impact_no": 1,
                           "m_feed_g": 6.0, "m_mother_g": 5.95, "m_debris_g": 0.045},)),
        Sheet("materials", (
            Column("material", kind="str"),
            Column("density", "kg_m3", min=0, min_exclusive=True, max=MAX_DENSITY_KG_M3,
                   description="particle envelope density"),
        ), unique=("material",), required=False, example_rows=({"material": "F-CLC", "density_kg_m3": 3300},),
            description="envelope density per material; a material missing here takes the density measured in "
                        "the campaign's characterisation/ folder (porosimetry), with provenance"),
        Sheet("sit_calibration", (
            Column("feed_lo", "um", min=0, min_exclusive=True),
            Column("feed_hi", "um", min=0, min_exclusive=True),
            Column("pressure", "barg", min=0),
            Column("velocity", "m_s", min=0, min_exclusive=True, max=MAX_VELOCITY_M_S),
        ), required=False, unique=("feed_lo_um", "feed_hi_um", "pressure_barg"),
            description="Scirocco particle velocity against nozzle pressure per feed cut (from the lab's "
                        "calibration, e.g. Ali et al. 2015)"),
        Sheet("sieve_analysis", (
            Column("run_id", kind="str"),
            Column("sieve", "um", min=0, description="sieve opening, 0 for the pan"),
            Column("retained", "g", min=0),
        ), required=False, unique=("run_id", "sieve_um"), description="full post-test sieving per run"),
        Sheet("settings", (
            Column("setting", kind="str"),
            Column("value", kind="str"),
        ), required=False, unique=("setting",)),
    ),
)

_SETTING_TYPES = {"fit_weighting": str, "fit_errors": str, "balance_resolution_g": float, "representative_size": str, "r_definition": str,
                  "fit_inclined": lambda s: str(s).strip().lower() in ("1", "true", "yes"), "cutoff_steps": int,
                  "model_selection": str, "selection_criterion": str, "selection_alpha": float}


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame | None:
    frames = [f for f in frames if f is not None and len(f)]
    if not frames:
        return None
    return pd.concat(frames, ignore_index=True)


def _tag(df: pd.DataFrame | None) -> pd.DataFrame | None:
    if df is None:
        return None
    df = df.copy()
    df["_file"] = df.attrs.get("file")
    return df


def _with_registry_densities(materials: pd.DataFrame, path: Path, missing: set, flags: list) -> pd.DataFrame:
    """Add the envelope densities of ``missing`` materials from the campaign's characterisation/ folder."""
    folder = path if path.is_dir() else path.parent
    campaign = folder.parent
    if not (campaign / "characterisation").is_dir():
        return materials
    rows = []
    for name, rec in load_materials(campaign, {"indentation": {}, "edx": {}}).items():
        rho = rec.value("density")
        if name.strip().lower() in missing and rho is not None:
            rows.append({"material": name, "density_kg_m3": float(rho)})
            flags.append(Flag("density_from_registry", f"material {name}",
                              f"density {rho:.6g} kg/m³ taken from {campaign / 'characterisation'} (not in sheet "
                              "'materials')", level="info"))
    return pd.concat([materials, pd.DataFrame(rows)], ignore_index=True) if rows else materials



def read_settings_sheet(book) -> dict:
    """Settings of a workbook's optional sheet 'settings', typed; a bad name or value names its row."""
    out = {}
    s = book.get("settings")
    if s is None:
        return out
    for i, r in s.iterrows():
        key = r["setting"].strip()
        if key not in _SETTING_TYPES:
            raise InputError("unknown setting", file=book.source("settings"), sheet="settings", row=int(r["_row"]),
                             column="setting", expected="one of " + ", ".join(_SETTING_TYPES), got=key)
        try:
            out[key] = _SETTING_TYPES[key](r["value"])
            if key == "cutoff_steps" and out[key] < 1:  # zero or negative steps put the cut-off at/above the feed
                raise InputError("cutoff_steps must be at least 1", expected="a whole number of sieves >= 1")
            if key in SELECTION_DEFAULTS:  # checked here, where the row can still be named
                selection_policy({key: out[key]})
        except InputError as e:
            raise InputError(e.message, file=book.source("settings"), sheet="settings", row=int(r["_row"]),
                             column="value", expected=e.expected, got=r["value"]) from None
        except ValueError:
            raise InputError("bad setting value", file=book.source("settings"), sheet="settings",
                             row=int(r["_row"]), column="value", got=r["value"]) from None
    return out


@dataclass
class ImpactSheets:
    """The validated sheets of every impact workbook at a path, pooled (``_file`` columns locate rows)."""

    runs: pd.DataFrame
    materials: pd.DataFrame
    calibration: pd.DataFrame | None
    sieve: pd.DataFrame | None
    settings: dict = field(default_factory=dict)  # from the sheets 'settings'
    flags: list = field(default_factory=list)
    files: list = field(default_factory=list)  # every raw file read


def read_impact(path: Path) -> ImpactSheets:
    """Read every impact workbook at ``path`` (a workbook, a CSV folder or a folder of them)."""
    path = Path(path)
    books = [read_workbook(f, SCHEMA) for f in find_workbooks(path, SCHEMA)]
    for b in books:  # per workbook, while the sheet still knows which header was read in another unit
        check_recovery(b["runs"], "m_feed_g", ("m_mother_g", "m_debris_g"), max_loss=MAX_LOSS_FRACTION)
    file_settings = {}
    for b in books:
        file_settings.update(read_settings_sheet(b))
    runs = _concat([_tag(b["runs"]) for b in books])
    if runs is None:
        raise InputError("no runs", file=path, sheet="runs", expected="at least one test row")
    materials = _concat([b.get("materials") for b in books])
    materials = (pd.DataFrame(columns=["material", "density_kg_m3"]) if materials is None
                 else materials.drop_duplicates("material", keep="first"))
    flags = [f for b in books for f in b.flags]
    missing = set(runs["material"].astype(str).str.strip().str.lower()) - set(
        materials["material"].astype(str).str.strip().str.lower())
    if missing:  # not typed twice: densities measured in the same campaign (thesis Table 2-4 route)
        materials = _with_registry_densities(materials, path, missing, flags)
    calib = _concat([_tag(b.get("sit_calibration")) for b in books])
    sieve = _concat([_tag(b.get("sieve_analysis")) for b in books])
    raw_files = sorted({Path(p) for b in books for p in (b.files if b.path.is_dir() else [b.path])}
                       | {Path(f) for b in books for f in b.files})
    return ImpactSheets(runs=runs, materials=materials, calibration=calib, sieve=sieve, settings=file_settings,
                        flags=flags, files=raw_files)
