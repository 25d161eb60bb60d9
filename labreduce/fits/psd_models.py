"""Two-parameter models of a cumulative size distribution, fitted by non-linear least squares (lmfit).

Models of the cumulative undersize Q(x) (fraction, 0..1; x in µm):

* ``ggs`` Gates-Gaudin-Schuhmann: Q = (x / k)^m for x < k, 1 above (k size modulus, m distribution modulus;
  Schuhmann 1940). Physically meaningful for the fine end; the fit uses the points below the largest Q < 1.
* ``rr`` Rosin-Rammler (RRSB, ISO 9276-3): Q = 1 − exp(−(x / x′)^n) (x′ at Q = 63.2 %, n uniformity).
* ``lognormal``: Q = Φ(ln(x / x50) / ln σg) (x50 median, σg geometric standard deviation).

Each fit is to the cumulative at the class upper edges within a fitted range (default 0.5 % ≤ Q ≤ 99.5 %, so
flat tails do not dominate), unweighted. Models are ranked by AIC = n ln(RSS/n) + 2k (least-squares form,
Burnham & Anderson 2002), not by R². Standard errors come from the scaled covariance of the Jacobian.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSD

MODELS = ("ggs", "rr", "lognormal")
MODEL_TITLES = {"ggs": "Gates-Gaudin-Schuhmann", "rr": "Rosin-Rammler", "lognormal": "log-normal"}
PARAM_UNITS = {"k_um": "um", "m": "dimensionless", "x_prime_um": "um", "n": "dimensionless", "x50_um": "um",
               "sigma_g": "dimensionless"}


def ggs_cdf(x, k_um, m):
    """Gates-Gaudin-Schuhmann Q(x) = min((x/k)^m, 1)."""
    x = np.asarray(x, float)
    return np.minimum((np.maximum(x, 0.0) / k_um) ** m, 1.0)


def rr_cdf(x, x_prime_um, n):
    """Rosin-Rammler Q(x) = 1 − exp(−(x/x′)^n)."""
    x = np.asarray(x, float)
    return 1.0 - np.exp(-((np.maximum(x, 0.0) / x_prime_um) ** n))


def lognormal_cdf(x, x50_um, sigma_g):
    """Log-normal Q(x) = Φ(ln(x/x50)/ln σg)."""
    x = np.asarray(x, float)
    with np.errstate(divide="ignore"):
        return ndtr(np.log(np.maximum(x, 1e-300) / x50_um) / np.log(sigma_g))


CDFS = {"ggs": (ggs_cdf, ("k_um", "m")), "rr": (rr_cdf, ("x_prime_um", "n")),
        "lognormal": (lognormal_cdf, ("x50_um", "sigma_g"))}


@dataclass
class PSDModelFit:
    """One fitted model (like lmfit's ModelResult, trimmed): values, standard errors, covariance, statistics."""

    model: str
    params: dict[str, float]
    stderr: dict[str, float]
    covariance: np.ndarray
    rss: float
    n: int
    aic: float
    bic: float
    r2: float
    fitted_range_um: tuple[float, float]
    x_um: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    success: bool = True
    message: str = ""
    target: str = "cumulative"

    @property
    def n_params(self) -> int:
        return len(self.params)

    def cdf(self, x_um):
        f, names = CDFS[self.model]
        return f(x_um, *(self.params[n] for n in names))

    def to_dict(self) -> dict:
        return {"model": self.model, "title": MODEL_TITLES[self.model],
                "parameters": {k: {"value": v, "stderr": self.stderr[k], "unit": PARAM_UNITS[k]}
                               for k, v in self.params.items()},
                "covariance": {"names": list(self.params), "matrix": np.asarray(self.covariance).tolist()},
                "aic": self.aic, "bic": self.bic, "rss": self.rss, "n": self.n, "r2": self.r2,
                "fitted_range_um": list(self.fitted_range_um), "target": self.target, "success": self.success}

    def report(self) -> str:
        lines = [f"[[{MODEL_TITLES[self.model]} fit]]",
                 f"    points {self.n}, fitted range {self.fitted_range_um[0]:.4g}-{self.fitted_range_um[1]:.4g} µm",
                 f"    AIC {self.aic:.3f}  BIC {self.bic:.3f}  RSS {self.rss:.4g}  R² {self.r2:.5f}"]
        for k, v in self.params.items():
            lines.append(f"    {k:<12} {v:12.6g} +/- {self.stderr[k]:.3g}")
        return "\n".join(lines)


def ls_information(rss: float, n: int, k: int) -> tuple[float, float]:
    """Least-squares AIC and BIC: n ln(RSS/n) + 2k, n ln(RSS/n) + k ln n (k counts fitted parameters)."""
    rss = max(rss, 1e-300)
    base = n * np.log(rss / n)
    return float(base + 2 * k), float(base + k * np.log(n))


def _points(psd: PSD, q_range):
    x = psd.hi
    q = np.minimum(psd.cumulative(), 1.0)
    lo, hi = q_range
    keep = (q >= lo) & (q <= hi)
    return x, q, keep


def _start(model, x, q):
    x50 = float(np.interp(0.5, q, x)) if q.max() >= 0.5 else float(x[-1])
    x16 = float(np.interp(0.159, q, x)) if q.max() >= 0.159 else x50 / 2
    x84 = float(np.interp(0.841, q, x)) if q.max() >= 0.841 else x50 * 2
    sg = max(np.sqrt(max(x84, 1e-12) / max(x16, 1e-12)), 1.05)
    if model == "lognormal":
        return {"x50_um": x50, "sigma_g": sg}
    if model == "rr":
        return {"x_prime_um": float(np.interp(0.632, q, x)) if q.max() >= 0.632 else x50,
                "n": max(1.0 / np.log(sg), 0.3)}
    # ggs: straight line in log-log below Q < 1
    m = q < 0.999
    if m.sum() >= 2:
        b, a = np.polyfit(np.log(x[m]), np.log(np.maximum(q[m], 1e-12)), 1)
        b = max(b, 0.05)
        return {"k_um": float(np.exp(-a / b)), "m": float(b)}
    return {"k_um": float(x[-1]), "m": 1.0}


def fit_model(psd: PSD, model: str, q_range=(0.005, 0.995), target: str = "cumulative") -> PSDModelFit:
    """Fit one model to the cumulative at the class upper edges with Q within ``q_range``.

    For ``ggs`` the range is further limited to Q < 1 (points at the plateau only pin k).

    ``target="cumulative"`` (default) fits Q(x_hi). Neighbouring cumulative values share their errors, so the
    standard errors, which assume independent residuals, are optimistic (typically several-fold too small).
    ``target="fractions"`` fits the class fractions ΔQ_i = Q(x_hi) − Q(x_lo) of the same classes instead;
    their residuals are close to independent and the standard errors are then usable as such.
    """
    import lmfit  # heavy: loaded when a fit runs

    if model not in CDFS:
        raise InputError("unknown PSD model", field="model", expected=", ".join(MODELS), got=model)
    f, names = CDFS[model]
    x, q, keep = _points(psd, q_range)
    if model == "ggs":
        keep &= q < 1.0 - 1e-9
    if keep.sum() < 3:
        raise InputError(f"too few points to fit the {MODEL_TITLES[model]} model", field="q_range",
                         expected=">= 3 class edges with Q inside the fitted range", got=int(keep.sum()))
    xf, qf = x[keep], q[keep]
    p0 = _start(model, xf, qf)
    params = lmfit.Parameters()
    for nm in names:
        lo = 1.0001 if nm == "sigma_g" else 1e-9
        params.add(nm, value=max(p0[nm], lo * 1.01), min=lo)

    if target == "cumulative":
        def resid(p):
            return f(xf, *(p[nm].value for nm in names)) - qf
    elif target == "fractions":
        xlo = psd.lo[keep]
        dq = psd.fractions[keep]

        def resid(p):
            a = [p[nm].value for nm in names]
            return (f(xf, *a) - f(xlo, *a)) - dq
    else:
        raise InputError("unknown fit target", field="target", expected="'cumulative' or 'fractions'", got=target)

    out = lmfit.minimize(resid, params, method="least_squares")
    # polish with Levenberg-Marquardt for the covariance
    out = lmfit.minimize(resid, out.params, method="leastsq")
    vals = {nm: float(out.params[nm].value) for nm in names}
    se = {nm: float(out.params[nm].stderr) if out.params[nm].stderr is not None else float("nan")
          for nm in names}
    cov = out.covar if out.covar is not None else np.full((len(names), len(names)), np.nan)
    r = resid(out.params)
    rss = float(np.sum(r ** 2))
    n = int(xf.size)
    aic, bic = ls_information(rss, n, len(names))
    yt = qf if target == "cumulative" else psd.fractions[keep]
    tss = float(np.sum((yt - yt.mean()) ** 2))
    return PSDModelFit(model, vals, se, np.asarray(cov), rss, n, aic, bic, 1 - rss / tss if tss > 0 else np.nan,
                       (float(xf.min()), float(xf.max())), xf, qf, bool(out.success), str(out.message), target)


def fit_psd_models(psd: PSD, models=MODELS, q_range=(0.005, 0.995), target: str = "cumulative",
                   skipped: list | None = None) -> list[PSDModelFit]:
    """Fit several models on the **same** points and return them ranked by AIC (best first).

    GGS is fitted on its own sub-range (Q < 1); when its point set differs from the others, its AIC is not
    comparable and it is ranked on the common points by re-evaluating its RSS there. A model that cannot be
    fitted (too few points) is left out and listed in ``skipped`` (when given); if none fits, the first error
    is raised.
    """
    fits, first_error = [], None
    for m in models:
        try:
            fits.append(fit_model(psd, m, q_range, target))
        except InputError as e:  # e.g. too few points below Q = 1 for GGS: the other models may still fit
            first_error = first_error or e
            if skipped is not None:
                skipped.append({"model": m, "reason": e.message})
    if not fits:
        raise InputError("no model could be fitted: " + "; ".join(
            f"{m}: {r['reason']}" for m, r in zip(models, skipped)) if skipped else first_error.message,
            field="q_range", expected=first_error.expected, got=first_error.got)
    x, q, keep = _points(psd, q_range)
    xs, qs = x[keep], q[keep]
    for ft in fits:
        # rank on a common point set: recompute RSS-based criteria on all points inside q_range
        if target == "cumulative":
            rss = float(np.sum((ft.cdf(xs) - qs) ** 2))
        else:
            rss = float(np.sum((ft.cdf(xs) - ft.cdf(psd.lo[keep]) - psd.fractions[keep]) ** 2))
        ft.aic, ft.bic = ls_information(rss, int(xs.size), ft.n_params)
        ft.rss, ft.n = rss, int(xs.size)
    return sorted(fits, key=lambda f: f.aic)
