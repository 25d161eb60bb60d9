"""A self-contained demo reduction for previewing report templates and for testing the renderer.

``python -m labreduce.campaign.demo OUT_DIR [--templates DIR]`` writes ``demo_report.pdf`` and
``campaign_summary.pdf`` from a synthetic straight-line breakage fit, so a lab can see its wording, section order
and logo without any data. The numbers are generated from known parameters with a fixed seed (ordinary least
squares, 95 % Student-t intervals) and flow through the same :class:`~labreduce.reports.Section` blocks a real
reduction returns.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from scipy import stats

from labreduce.campaign.report import render_campaign_report
from labreduce.core.errors import Flag
from labreduce.core.result import ReductionResult
from labreduce.kinds import ExperimentKind
from labreduce.reports import (Equation, Figure, Paragraph, Section, Table, fmt_interval, fmt_number, fmt_pm,
                               render_kind_report)

DEMO_KIND = ExperimentKind(name="demo", title="Demo breakage tests", reduce=lambda path, **s: None,
                           folder="demo")


def _ols(x: np.ndarray, y: np.ndarray) -> dict:
    """Straight line y = slope·x + intercept by ordinary least squares with standard errors and 95 % intervals."""
    n = len(x)
    X = np.column_stack([np.ones(n), x])
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ beta
    s2 = float(resid @ resid) / (n - 2)
    cov = s2 * np.linalg.inv(X.T @ X)
    se = np.sqrt(np.diag(cov))
    t = stats.t.ppf(0.975, n - 2)
    r2 = 1 - float(resid @ resid) / float(((y - y.mean()) ** 2).sum())
    return {"slope": float(beta[1]), "slope_se": float(se[1]),
            "slope_ci95": [float(beta[1] - t * se[1]), float(beta[1] + t * se[1])],
            "intercept": float(beta[0]), "intercept_se": float(se[0]),
            "intercept_ci95": [float(beta[0] - t * se[0]), float(beta[0] + t * se[0])], "r2": r2, "n": n,
            "covariance": cov.tolist()}


@dataclass
class DemoResult(ReductionResult):
    """Extent of breakage R against X = ρ d v² for one material, fitted by a straight line (thesis Eq 3-13)."""

    x: np.ndarray = field(default_factory=lambda: np.array([]))
    y: np.ndarray = field(default_factory=lambda: np.array([]))
    material: str = "demo material"
    dates: tuple[str, str] | None = None
    fit: dict = field(default_factory=dict)
    axis_labels: tuple[str, str] = ("X = ρ_p d_p v_p² [J m⁻²]", "extent of breakage R [-]")

    def to_json(self) -> dict:
        return {"kind": self.kind, "material": self.material, "fit": self.fit,
                "points": [{"X_J_m2": float(a), "R": float(b)} for a, b in zip(self.x, self.y)],
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def materials(self) -> list[str]:
        return [self.material]

    def date_range(self):
        return self.dates

    def tables(self) -> dict:
        return {"points": pd.DataFrame({"X [J m⁻²]": self.x, "R [-]": self.y})}

    def figures(self) -> dict:
        fig, ax = plt.subplots(figsize=(6.0, 3.8))
        ax.plot(self.x, self.y, "o", ms=4, mfc="none", label="measured R")
        xs = np.linspace(0, self.x.max() * 1.05, 50)
        ax.plot(xs, self.fit["slope"] * xs + self.fit["intercept"], "-", label="straight-line fit")
        ax.set_xlabel(self.axis_labels[0])
        ax.set_ylabel(self.axis_labels[1])
        ax.set_title(f"Breakability: {self.material}")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        return {"breakability": fig}

    def report_sections(self) -> list:
        f = self.fit
        fits = pd.DataFrame([
            {"quantity": "αH/K_c² [m² J⁻¹]", "value": f["slope"], "± SE": f["slope_se"],
             "95 % interval": fmt_interval(*f["slope_ci95"])},
            {"quantity": "intercept [-]", "value": f["intercept"], "± SE": f["intercept_se"],
             "95 % interval": fmt_interval(*f["intercept_ci95"])},
            {"quantity": "R² [-]", "value": f["r2"], "± SE": None, "95 % interval": "–"},
        ])
        figs = [Figure(f"{name}: R against X with the fitted line", fig) for name, fig in self.figures().items()]
        return [
            Section("Methods", [Paragraph("Each point is one impact test; the line is fitted by ordinary least "
                                          "squares with an intercept."),
                                Equation("R = (αH/K_c²)·ρ_p d_p v_p² − b_sp", "3-13")]),
            Section("Breakability fit", [
                Paragraph(f"Slope {fmt_pm(f['slope'], f['slope_se'])} m² J⁻¹ from {f['n']} tests "
                          f"(R² = {fmt_number(f['r2'])})."),
                Table("Straight-line fit of R against X (95 % intervals)", fits), *figs]),
            Section("Transition velocity", [Equation("v_p0 = √(b_sp / (αH/K_c² · ρ_p d_p))", "3-14"),
                                            Paragraph("Derived from the fit above.")]),
        ]

    def summary_rows(self) -> list[dict]:
        f = self.fit
        return [{"material": self.material, "quantity": "αH/K_c²", "value": f["slope"], "unit": "m^2/J",
                 "ci95_lo": f["slope_ci95"][0], "ci95_hi": f["slope_ci95"][1], "n": f["n"]}]

    def kernels(self) -> list[dict]:
        f = self.fit
        return [{"type": "single_particle", "material": self.material, "equation": "Eq 3-13/3-14",
                 "parameters": {"alpha_H_Kc2": {"value": f["slope"], "unit": "m^2/J", "stderr": f["slope_se"]},
                                "b_sp": {"value": -f["intercept"], "unit": "dimensionless",
                                         "stderr": f["intercept_se"]}},
                 "validity": {"X": {"min": float(self.x.min()), "max": float(self.x.max()), "unit": "J/m^2"}},
                 "source": "fit", "notes": "demo"}]


def demo_result(files=(), *, slope: float = 2.7e-5, b_sp: float = 1.5e-3, n: int = 24, seed: int = 7,
                flags: list[Flag] | None = None, settings: dict | None = None, **kw) -> DemoResult:
    """A :class:`DemoResult` with R = slope·X − b_sp plus 3 % Gaussian scatter (fixed seed)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(60.0, 900.0, n)
    y = (slope * x - b_sp) * (1 + 0.03 * rng.standard_normal(n))
    fit = _ols(x, y)
    if flags is None:
        flags = [Flag("excluded", "test 7", "above the fragmentation threshold R′ = 0.39: not in the fit", "info"),
                 Flag("warning", "test 12", "mass balance loss 2.4 % exceeds 1 %")]
    if settings is None:
        settings = {"threshold": 0.15, "sieve_series_um": [106, 125, 150, 180, 212], "basis": "bed mass",
                    "fit_inclined": True}
    return DemoResult(kind="demo", files=[Path(f) for f in files], flags=list(flags), settings=settings, x=x, y=y,
                      fit=fit, **kw)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Render a demo report (preview your templates without data).")
    p.add_argument("out", type=Path)
    p.add_argument("--templates", type=Path)
    a = p.parse_args(argv)
    res = demo_result(dates=("2019-03-01", "2019-04-12"))
    render_kind_report(DEMO_KIND, res, a.out / "demo_report.pdf", templates=a.templates)
    render_campaign_report(Path("demo_campaign"), [(DEMO_KIND, res)], a.out / "campaign_summary.pdf",
                           kernels=res.kernels(), templates=a.templates)
    print(f"wrote {a.out / 'demo_report.pdf'} and {a.out / 'campaign_summary.pdf'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

