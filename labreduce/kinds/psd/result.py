"""The result of the psd kind: statistics per record, model fits, debris deconvolutions and their kernels."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.format import fmt_number as fn
from labreduce.core.result import ReductionResult
from labreduce.fits.psd_models import CDFS
from labreduce.psd.figures import overlay_figure


@dataclass
class PSDCampaignResult(ReductionResult):
    samples: list[dict] = field(default_factory=list)
    fits: list[dict] = field(default_factory=list)
    mixtures: list[dict] = field(default_factory=list)
    kernel_entries: list[dict] = field(default_factory=list)
    curves: list = field(default_factory=list, repr=False)  # [(legend label, volume-basis PSD)] of every record

    def to_json(self) -> dict:
        return {"samples": self.samples, "fits": self.fits, "mixtures": self.mixtures,
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def report(self) -> str:
        """Volume statistics per record (µm), the best model by AIC, and the debris deconvolutions."""
        def um(v):
            return "–" if v is None else f"{v:.4g}"

        lines = [f"[[psd reduction]] {len(self.files)} file(s), {len(self.samples)} record(s)"]
        for s in self.samples:
            lines.append(f"    {Path(s['file']).name} #{s['record']}: Dv10 {um(s.get('dv10_um'))} µm, Dv50 "
                         f"{um(s.get('dv50_um'))} µm, Dv90 {um(s.get('dv90_um'))} µm, D[3,2] {um(s.get('d32_um'))} µm, "
                         f"D[4,3] {um(s.get('d43_um'))} µm, span {um(s.get('span'))}")
            best = [f for f in self.fits if (f["file"], f["record"]) == (s["file"], s["record"]) and f["rank"] == 1]
            if best:
                lines.append(f"        best model (AIC): {best[0]['model']}")
        for m in self.mixtures:
            comps = "; ".join(f"w = {c['weight']:.3f}, e_a = {c['params']['e_a']:.3g}, e_b = {c['params']['e_b']:.3g}"
                              for c in m["components"])
            lines.append(f"    debris {Path(m['file']).name}: {m['n_components']} beta component(s) on "
                         f"[0, {m['d_max_um']:g} µm]: {comps}")
        lines += [f"    {fl}" for fl in self.flags]
        return "\n".join(lines)

    def tables(self) -> dict[str, pd.DataFrame]:
        cols = ["file", "format", "name", "record", "dv10_um", "dv50_um", "dv90_um", "d32_um", "d43_um", "span"]
        t = {"statistics": pd.DataFrame([{k: s.get(k) for k in cols} for s in self.samples])}
        if self.fits:
            t["model_fits"] = pd.DataFrame(self.fits)
        return t

    def figures(self) -> dict:
        cached = getattr(self, "_figure_cache", None)
        if cached is None:
            cached = self._figure_cache = ({"psd_overlay": overlay_figure(self.curves, self.model_curves())}
                                           if self.files else {})
        return dict(cached)

    def model_curves(self) -> list:
        """The best model (rank 1 by AIC) of every record as ``(curve label, x µm, Q)`` for the overlay figure."""
        out = []
        for label, v in self.curves:
            best = [f for f in self.fits if f.get("rank") == 1 and f["record"] == v.record
                    and Path(f["file"]).name[:30] in label]
            if not best or best[0]["model"] not in CDFS:
                continue
            cdf, names = CDFS[best[0]["model"]]
            e = v.edges_um[v.edges_um > 0]
            x = np.geomspace(e[0], e[-1], 120)
            out.append((label, x, cdf(x, *(best[0][n] for n in names))))
        return out

    def report_sections(self) -> list:
        rows = [{"file": Path(s["file"]).name[:34], "record": s["record"], "Dv10 [µm]": fn(s.get("dv10_um")),
                 "Dv50 [µm]": fn(s.get("dv50_um")), "Dv90 [µm]": fn(s.get("dv90_um")),
                 "D[3,2] [µm]": fn(s.get("d32_um")), "D[4,3] [µm]": fn(s.get("d43_um")),
                 "span [-]": fn(s.get("span"))} for s in self.samples]
        sec = Section("Particle size distributions", [
            Paragraph("Statistics follow ISO 9276-2: moment means D[p,q] from class geometric-mean sizes, "
                      "percentiles by interpolation of the cumulative volume curve (the instrument family's own "
                      "method where known, see docs/psd.md). Model fits (Gates-Gaudin-Schuhmann, Rosin-Rammler, "
                      "log-normal) are ranked by AIC."),
            Equation("D[p,q] = (Σ x_i^(p−3) q3_i / Σ x_i^(q−3) q3_i)^(1/(p−q))", "ISO 9276-2"),
            Table("Volume-basis statistics of every record", pd.DataFrame(rows))])
        if self.fits:
            best = [f for f in self.fits if f.get("rank") == 1]
            sec.blocks.append(Table("Best model per record (lowest AIC)", pd.DataFrame(
                [{"file": Path(f["file"]).name[:34], "record": f["record"], "model": f["model"],
                  "AIC [-]": fn(f["aic"])} for f in best])))
        for m in self.mixtures:
            comps = "; ".join(f"w={fn(c['weight'])} " + ", ".join(f"{k}={fn(v)}" for k, v in c["params"].items())
                              for c in m["components"])
            sec.blocks.append(Paragraph(f"{Path(m['file']).name} record {m['record']}: debris PSD deconvolved into "
                                        f"{m['n_components']} beta component(s) on [0, {fn(m['d_max_um'])} µm] "
                                        f"(chosen by BIC): {comps}."))
        for name, fig in self.figures().items():
            sec.blocks.append(Figure("Overlaid volume densities q3* (left) and cumulative Q3 (right) of every record; "
                                     "dashed: the best model by AIC fitted to each record's Q3", fig))
        return [sec]

    def summary_rows(self) -> list[dict]:
        return [{"experiment": "psd", "material": "", "condition": f"{Path(s['file']).name} #{s['record']}",
                 "n": 1, "quantity": "D[4,3]", "value": s.get("d43_um"), "unit": "um", "ci95_lo": None,
                 "ci95_hi": None} for s in self.samples if s.get("d43_um") is not None]

    def kernels(self) -> list[dict]:
        return list(self.kernel_entries)
