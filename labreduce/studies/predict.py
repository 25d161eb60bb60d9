"""PBM predictions with uncertainty: the kernel parameters drawn from their fitted joint distribution
(:mod:`labreduce.studies.sampling`), one PBM run per draw on Dask (:mod:`labreduce.studies.engine`), and the
median and the 5-95 % band of every outcome (:mod:`labreduce.studies.outcomes`).

The bands are empirical percentiles of the successful samples (linear interpolation between order statistics);
they are the spread the kernel covariance alone causes, at fixed numerics and operating conditions, not a
model-form error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.document import Figure, Paragraph, Section, Table
from labreduce.core.errors import Flag, InputError
from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.pbm import parse, run_config
from labreduce.pbm.grid import choose_grid
from labreduce.pbm.model import class_edges
from labreduce.studies.engine import run_tasks
from labreduce.studies.outcomes import SCALARS, outcomes

PERCENTILES = (5.0, 50.0, 95.0)
DEFAULT_ACCURACY = 0.005  # the work-precision choice of `pbm run` for flowsheet files (issue 8)


def numerics(raw: dict, *, accuracy: float | None = DEFAULT_ACCURACY, scheme: str | None = None,
             dt: float | None = None, classes: int | None = None, days: float | None = None) -> dict:
    """Scheme, step, classes and duration of every sample run: the values given, the rest from the
    work-precision table at ``accuracy`` (a configuration with its own class edges, such as the validation case's
    82 laser-diffraction classes, keeps them), or the configuration's own when ``accuracy`` is None."""
    sim = raw.get("simulation", {})
    out = {"scheme": scheme, "dt_s": dt, "n_classes": classes, "t_days": days, "from": "given"}
    if accuracy is not None and None in (scheme, dt, classes):
        n, g_dt, g_scheme = choose_grid(accuracy, metrics="all")
        out["scheme"] = scheme or g_scheme
        if out["scheme"] == g_scheme and dt is None:
            out["dt_s"] = g_dt
        if classes is None and not sim.get("edges_um"):
            out["n_classes"] = n
        out["from"] = f"accuracy {100 * accuracy:g} % (work-precision table)"
    if classes is not None and classes < 2:
        raise InputError("need at least 2 classes", field="--classes", got=classes)
    return out


def with_absolute_paths(raw: dict, source) -> dict:
    """A copy of ``raw`` whose initial-PSD file path is absolute (a flowsheet file names it relative to itself;
    the workers parse the mapping without knowing the file)."""
    psd = raw.get("initial_psd") or {}
    if not source or psd.get("kind") != "file" or not psd.get("path") or Path(psd["path"]).is_absolute():
        return raw
    out = {**raw, "initial_psd": {**psd, "path": str((Path(source).parent / psd["path"]).resolve())}}
    return out


def run_sample(payload: dict) -> dict:
    """One sample (runs on a Dask worker): parse the configuration, run the PBM with the drawn kernels, keep the
    outcomes."""
    raw, num = payload["raw"], payload["numerics"]
    cfg = parse(raw)
    if num.get("n_classes"):
        cfg.simulation["edges_um"] = None
    res = run_config(cfg, payload["kernels"], scheme=num.get("scheme"), dt=num.get("dt_s"),
                     t_days=num.get("t_days"), n_classes=num.get("n_classes"), kernel_source=payload["source"])
    return {"index": payload["index"], **outcomes(res)}


def band(values) -> dict:
    """Median and 5-95 % band of the finite ``values`` (n = how many were finite)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return {"p05": math.nan, "median": math.nan, "p95": math.nan, "n": 0}
    p = np.percentile(v, PERCENTILES)
    return {"p05": float(p[0]), "median": float(p[1]), "p95": float(p[2]), "n": int(v.size)}


@dataclass
class PredictionResult:
    """Median and 5-95 % bands of the PBM outcomes over kernel draws (lmfit-style: numbers, report, JSON)."""

    case: str
    samples: int
    seed: int
    numerics: dict
    kernels: dict  # KernelDistribution.describe()
    edges_um: np.ndarray
    records: list  # successful sample outcomes, sorted by index
    failures: list = field(default_factory=list)
    retried: list = field(default_factory=list)
    engine: dict = field(default_factory=dict)
    flags: list = field(default_factory=list)
    kind: str = "pbm_predict"

    # ------------------------------------------------------------------ numbers
    @property
    def n_ok(self) -> int:
        return len(self.records)

    def bands(self) -> dict:
        """{outcome: {p05, median, p95, n, unit}} of the scalar outcomes."""
        return {k: {**band([r[k] for r in self.records]), "unit": u} for k, (u, _) in SCALARS.items()}

    def makeup_time_bands(self) -> list:
        """Band of the k-th make-up time [days] over the samples that had a k-th make-up."""
        kmax = max((len(r["makeup_days"]) for r in self.records), default=0)
        return [{"makeup": k + 1, **band([r["makeup_days"][k] for r in self.records if len(r["makeup_days"]) > k])}
                for k in range(kmax)]

    def q3_band(self) -> pd.DataFrame:
        """Final bed PSD: cumulative undersize Q3 [%] at each upper class edge, median and 5-95 % band."""
        q = np.asarray([r["q3"] for r in self.records], float) * 100.0
        e = self.edges_um
        if q.size == 0:
            q = np.full((1, len(e) - 1), np.nan)
        p = np.percentile(q, PERCENTILES, axis=0)
        return pd.DataFrame({"size_um": e[1:], "Q3_p05_percent": p[0], "Q3_median_percent": p[1],
                             "Q3_p95_percent": p[2]})

    def samples_table(self) -> pd.DataFrame:
        """One row per successful sample: its index and scalar outcomes."""
        return pd.DataFrame([{"sample": r["index"], **{k: r[k] for k in SCALARS}} for r in self.records],
                            columns=["sample", *SCALARS])

    # ------------------------------------------------------------------ outputs
    def to_json(self) -> dict:
        return {"case": self.case, "samples": self.samples, "seed": self.seed, "succeeded": self.n_ok,
                "failed": self.failures, "retried": self.retried, "numerics": self.numerics,
                "kernels": self.kernels, "percentiles": list(PERCENTILES), "bands": self.bands(),
                "makeup_times_days": self.makeup_time_bands(),
                "bed_q3": self.q3_band().to_dict(orient="list"),
                "records": [{"sample": r["index"], **{k: r[k] for k in SCALARS}, "makeup_days": r["makeup_days"]}
                            for r in self.records], "engine": self.engine,
                "flags": [f.to_dict() for f in self.flags]}

    def report(self) -> str:
        fixed = self.kernels.get("fixed", [])
        varied = self.kernels.get("varied", [])
        lines = [f"PBM prediction {self.case}: {self.n_ok} of {self.samples} samples (seed {self.seed}), "
                 f"{self.numerics.get('scheme')} scheme, dt {self.numerics.get('dt_s')} s, "
                 f"classes {self.numerics.get('n_classes') or len(self.edges_um) - 1}"
                 f" ({self.numerics.get('from')})",
                 "  kernels sampled: " + (", ".join(f"{v['kernel']} ({', '.join(v['parameters'])})" for v in varied)
                                          or "none"),
                 "  kernels fixed: " + (", ".join(f"{f['kernel']} [{f['reason']}]" for f in fixed) or "none"),
                 f"  {'outcome':<38} {'median':>12} {'5 %':>12} {'95 %':>12}"]
        for k, b in self.bands().items():
            lines.append(f"  {SCALARS[k][1] + ' [' + b['unit'] + ']':<38} {b['median']:>12.5g} {b['p05']:>12.5g} "
                         f"{b['p95']:>12.5g}" + (f"  (n={b['n']})" if b["n"] != self.n_ok else ""))
        for m in self.makeup_time_bands():
            lines.append(f"  make-up {m['makeup']} time [days]{'':<17} {m['median']:>12.5g} {m['p05']:>12.5g} "
                         f"{m['p95']:>12.5g}  (n={m['n']})")
        for r in self.retried:
            lines.append(f"  sample {r['index']} succeeded on its retry (first attempt: {r['error']})")
        for f in self.failures:
            lines.append(f"  sample {f['index']} FAILED twice: {f['errors'][-1]}")
        for f in self.flags:
            lines.append(f"  {f}")
        return "\n".join(lines)

    def figure(self):
        """The band figure: final bed Q3 (median, 5-95 %) against size, and the spread of d32, mass lost and
        make-ups."""
        import matplotlib  # heavy: loaded only when figures are drawn

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        q = self.q3_band()
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        ax[0].fill_between(q["size_um"], q["Q3_p05_percent"], q["Q3_p95_percent"], alpha=0.35, label="5-95 %")
        ax[0].plot(q["size_um"], q["Q3_median_percent"], label="median")
        ax[0].set_xscale("log")
        ax[0].set_xlabel("particle size [um]")
        ax[0].set_ylabel("Q3 [%]")
        ax[0].set_title(f"final bed PSD, {self.n_ok} samples")
        ax[0].legend()
        b = self.bands()
        names = [k for k in ("bed_d32_um", "bed_d43_um", "loss_d32_um", "mass_lost_kg", "first_makeup_days")
                 if b[k]["n"] > 0]
        for j, k in enumerate(names):
            med = b[k]["median"]
            rel = [(b[k]["median"] - b[k]["p05"]) / med * 100, (b[k]["p95"] - b[k]["median"]) / med * 100] \
                if med else [0, 0]
            ax[1].errorbar([j], [0.0], yerr=[[rel[0]], [rel[1]]], fmt="o", capsize=5)
            ax[1].annotate(f"{med:.4g} {b[k]['unit']}", (j, 0), textcoords="offset points", xytext=(6, 4),
                           fontsize=8)
        ax[1].set_xticks(range(len(names)), [SCALARS[k][1] for k in names], rotation=25, ha="right", fontsize=8)
        ax[1].set_ylabel("5-95 % band about the median [%]")
        ax[1].axhline(0, color="0.6", lw=0.8)
        for a in ax:
            a.grid(alpha=0.3)
        fig.suptitle(f"PBM {self.case}: uncertainty from the kernel covariance (seed {self.seed})")
        fig.tight_layout()
        return fig

    def report_sections(self) -> list:
        b = self.bands()
        rows = [{"outcome": SCALARS[k][1], "unit": v["unit"], "median": v["median"], "5 %": v["p05"],
                 "95 %": v["p95"], "n": v["n"]} for k, v in b.items()]
        fixed = self.kernels.get("fixed", [])
        text = (f"{self.samples} draws of the kernel parameters from their fitted joint distribution (multivariate "
                "normal per kernel, on the log scale for parameters that must stay positive; seed "
                f"{self.seed}, sample i uses child i of the seed sequence). Kernels run fixed: "
                + (", ".join(f"{f['kernel']} ({f['reason']})" for f in fixed) or "none") + ". "
                f"{self.n_ok} samples succeeded, {len(self.failures)} failed twice, {len(self.retried)} needed "
                "their retry.")
        return [Section("Prediction with uncertainty", [Paragraph(text), Table("Median and 5-95 % band",
                                                                               pd.DataFrame(rows)),
                                                        Figure("Final bed PSD band and outcome spread",
                                                               self.figure())])]

    def write(self, out) -> list[Path]:
        """``prediction.json``, ``prediction_samples.csv``, ``prediction_bed_q3.csv``, ``prediction_bands.png``."""
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        fig = self.figure()
        paths = [write_json(out / "prediction.json", self.to_json()),
                 write_csv(out / "prediction_samples.csv", self.samples_table()),
                 write_csv(out / "prediction_bed_q3.csv", self.q3_band()),
                 save_figure(fig, out / "prediction_bands.png")]
        plt.close(fig)
        return paths


def predict(raw: dict, dist, *, samples: int, seed: int, numerics_: dict | None = None, workers: int | None = None,
            scheduler: str | None = None, processes: bool = True, progress=None, client=None) -> PredictionResult:
    """Run ``samples`` PBM runs of the flowsheet mapping ``raw`` with kernels drawn from ``dist``
    (:class:`~labreduce.studies.sampling.KernelDistribution`) and return their bands."""
    if not isinstance(samples, int) or samples < 1:
        raise InputError("the number of samples must be a positive integer", field="--samples", got=samples,
                         expected="an integer >= 1")
    num = numerics_ or numerics(raw)
    cfg = parse(raw)  # bad configurations fail here, once, not on every worker
    edges = class_edges(cfg, num.get("n_classes")) * 1e6
    payloads = [{"raw": raw, "numerics": num, "kernels": dist.draw(i, seed), "index": i, "source": dist.source}
                for i in range(samples)]
    er = run_tasks(run_sample, payloads, workers=workers, scheduler=scheduler, processes=processes,
                   progress=progress, desc=f"predict {cfg.name}", client=client)
    flags = []
    if er.failures:
        flags.append(Flag("failed_samples", "predict", f"{len(er.failures)} of {samples} samples failed twice and "
                          "are not in the bands: " + ", ".join(str(f["index"]) for f in er.failures), "warning"))
    if dist.fixed:
        flags.append(Flag("fixed_kernels", "predict", "run at their fitted values (no covariance): "
                          + ", ".join(n for n, _ in dist.fixed), "info"))
    return PredictionResult(case=cfg.name, samples=samples, seed=seed, numerics=num, kernels=dist.describe(),
                            edges_um=np.asarray(edges), records=[r for r in er.results if r is not None],
                            failures=er.failures, retried=er.retried, engine=er.engine, flags=flags)
