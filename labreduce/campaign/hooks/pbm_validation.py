"""Campaign hook: where the jet folder carries initial and final bed PSDs, ``labreduce run`` validates the
campaign kernels with the PBM (``<out>/pbm_validation/``). Runs after the kernels hook (default hook order 50; kernels 20)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce import kernels as kmod
from labreduce.campaign.hooks import register
from labreduce.core.errors import InputError
from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.kinds.jet.validation import history_material, validate
from labreduce.pbm import from_kernel_set, thesis_kernels


def _validation_kernels(out: Path, workbook: Path):
    """The PBM kernels: the campaign's ``<out>/kernels.json`` (written by the kernels hook) for the workbook's
    material, else the thesis Table 6-2 set; with a phrase naming the source."""
    kfile = Path(out) / "kernels.json"
    if kfile.is_file():
        try:
            kernels, _ = from_kernel_set(kmod.load(kfile), material=history_material(workbook))
            return kernels, f"campaign kernels ({kfile.name})"
        except InputError as e:  # campaign kernels unusable for the model: fall back to the thesis set, say so
            return thesis_kernels("table6-2"), f"thesis Table 6-2 (campaign kernels not usable: {e})"
    return thesis_kernels("table6-2"), "thesis Table 6-2"


def campaign_hook(campaign, out, results=None, report: bool = True) -> dict | None:
    """``labreduce run`` hook: when the jet campaign folder has ``bed_psd/initial.csv`` and ``bed_psd/final.csv``
    and a jet workbook, run the validation with the campaign kernels (or the thesis Table 6-2 set) and write
    ``<out>/pbm_validation/`` (validation.json, validation_psd.png, validation_psd.csv)."""
    jet = Path(campaign) / "jet"
    ini, fin = jet / "bed_psd" / "initial.csv", jet / "bed_psd" / "final.csv"
    books = sorted(p for p in jet.glob("*.xlsx") if not p.name.startswith("~$")) if jet.is_dir() else []
    if not (ini.is_file() and fin.is_file() and books):
        return None
    kernels, src = _validation_kernels(out, books[0])
    v = validate(ini, fin, books[0], kernels, scheme="fast", dt=60.0, kernel_source=src)
    dest = Path(out) / "pbm_validation"
    dest.mkdir(parents=True, exist_ok=True)
    doc = v.to_json()
    doc["run"].pop("wall_s", None)  # a measurement of this machine, not a result: reruns stay identical
    write_json(dest / "validation.json", doc)
    save_figure(v.figure(), dest / "validation_psd.png")
    e = v.edges_um
    write_csv(dest / "validation_psd.csv", pd.DataFrame({"size_lo_um": e[:-1], "size_hi_um": e[1:],
                                                         "initial": v.x_initial, "final_measured": v.x_final_measured,
                                                         "final_pbm": v.x_final_predicted}))
    return {"pbm_validation": {**v.errors, "path": dest.relative_to(out).as_posix(), "kernels": src}}


register(campaign_hook)
