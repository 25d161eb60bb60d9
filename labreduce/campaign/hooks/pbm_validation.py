"""Campaign hook: where the jet folder carries initial and final bed PSDs, ``labreduce run`` runs the PBM over the
campaign's EXP 1 history with the campaign kernels (``<out>/pbm_validation/``): the loss-rate history against the
weighings (thesis Fig 6-11), the final bed sizes and Eq 6-77 against the final PSD. A final PSD marked SYNTHETIC
in its header (the bundled example: the model's own output plus noise) is written up as a pipeline check, never
as a validation. Runs after the kernels hook (order 50; kernels 20)."""
from __future__ import annotations

from pathlib import Path

from labreduce.campaign.hooks import register
from labreduce.core.errors import InputError
from labreduce.kinds.jet.validation import history_material
from labreduce.studies import sampling
from labreduce.studies.validate import validate_exp1


def _validation_kernels(out: Path, workbook: Path):
    """The kernel distribution: the campaign's ``<out>/kernels.json`` (written by the kernels hook) for the
    workbook's material, else the thesis Table 6-2 set; with a phrase naming the source."""
    kfile = Path(out) / "kernels.json"
    if kfile.is_file():
        try:
            ks = sampling.load_kernel_file(kfile)
            return sampling.distribution(ks, history_material(workbook), kernel_set="table6-2",
                                         source=f"campaign kernels ({kfile.name})")
        except InputError as e:  # campaign kernels unusable for the model: fall back to the thesis set, say so
            return sampling.distribution(None, kernel_set="table6-2",
                                         source=f"thesis Table 6-2 (campaign kernels not usable: {e})")
    return sampling.distribution(None, kernel_set="table6-2", source="thesis Table 6-2")


def campaign_hook(campaign, out, results=None, report: bool = True) -> dict | None:
    """``labreduce run`` hook: when the jet campaign folder has ``bed_psd/initial.csv`` and ``bed_psd/final.csv``
    and a jet workbook, run the EXP 1 comparison with the campaign's central kernels (in this process, no
    sampling) and write ``<out>/pbm_validation/``."""
    jet = Path(campaign) / "jet"
    ini, fin = jet / "bed_psd" / "initial.csv", jet / "bed_psd" / "final.csv"
    books = sorted(p for p in jet.glob("*.xlsx") if not p.name.startswith("~$")) if jet.is_dir() else []
    if not (ini.is_file() and fin.is_file() and books):
        return None
    dist = _validation_kernels(out, books[0])
    v = validate_exp1(books[0], dist, initial_psd=ini, final_psd=fin, samples=0, dt=60.0, workers=0)
    dest = Path(out) / "pbm_validation"
    v.write(dest)
    key = "synthetic_check" if v.synthetic_final else "validation"
    return {"pbm_validation": {"final_psd": "synthetic" if v.synthetic_final else "measured", key: v.errors(),
                               "loss_rate": v.loss_rate_stats(), "path": dest.relative_to(out).as_posix(),
                               "kernels": dist.source}}


register(campaign_hook)
