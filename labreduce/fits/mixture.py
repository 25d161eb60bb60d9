"""Deconvolution of a multimodal PSD into a mixture of Gaussian-in-log-size or beta components.

The model is fitted to the class fractions ΔQ_i (not a sampled density), so any class widths work:

* Gaussian in ln x (log-normal components): ΔF_k,i = Φ((ln x_hi − μ_k)/s_k) − Φ((ln x_lo − μ_k)/s_k);
  the component median is e^μ, its mode in the q* (per ln x) density is e^μ too.
* Beta on [0, d_max] (thesis Eq 6-60, Ray et al. 1987): density
  (1/d_max) Γ(e_a+e_b+2)/(Γ(e_a+1)Γ(e_b+1)) z^e_a (1−z)^e_b, z = x/d_max, i.e. the Beta(e_a+1, e_b+1)
  distribution; ΔF_k,i = I_z_hi(e_a+1, e_b+1) − I_z_lo(...) (regularised incomplete beta). Mode d_max·e_a/(e_a+e_b).

Mixture x = Σ w_k F_k with w on the simplex (stick-breaking parameters v_k ∈ [0, 1]); for two beta components
w_1 is the thesis's β (Eq 6-61). Fitted by unweighted least squares (lmfit, several starts); the number of
components is chosen by BIC (or AIC) over 1..max_components, least-squares form n ln(RSS/n) + p ln n.
Components are reported in order of increasing mode.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.special import betainc, ndtr

from labreduce.core.errors import InputError
from labreduce.fits.psd_models import ls_information
from labreduce.psd.distribution import PSD, truncate
from labreduce.psd.stats import modes, percentile

KINDS = ("lognormal", "beta")


@dataclass
class MixtureComponent:
    kind: str
    weight: float
    weight_se: float
    params: dict[str, float]
    stderr: dict[str, float]

    @property
    def mode_um(self) -> float:
        p = self.params
        if self.kind == "beta":
            s = p["e_a"] + p["e_b"]
            return p["d_max_um"] * p["e_a"] / s if s > 0 else 0.5 * p["d_max_um"]
        return float(np.exp(p["mu"]))

    def to_dict(self) -> dict:
        return {"kind": self.kind, "weight": self.weight, "weight_se": self.weight_se, "mode_um": self.mode_um,
                "parameters": {k: {"value": v, "stderr": self.stderr.get(k, float("nan"))}
                               for k, v in self.params.items()}}


@dataclass
class MixtureFit:
    """A fitted mixture with K components (like lmfit's result: values, errors, covariance, statistics)."""

    kind: str
    components: list[MixtureComponent]
    rss: float
    n: int
    n_params: int
    aic: float
    bic: float
    d_max_um: float | None
    param_names: list[str]
    covariance: np.ndarray | None = field(repr=False, default=None)
    success: bool = True

    @property
    def n_components(self) -> int:
        return len(self.components)

    def class_fractions(self, edges_um) -> np.ndarray:
        """Mixture fraction in each class of ``edges_um`` (not renormalised)."""
        e = np.asarray(edges_um, float)
        out = np.zeros(e.size - 1)
        for c in self.components:
            out += c.weight * _component_cdf_diff(self.kind, e, c.params)
        return out

    def to_dict(self) -> dict:
        return {"kind": self.kind, "n_components": self.n_components, "rss": self.rss, "n": self.n,
                "n_params": self.n_params, "aic": self.aic, "bic": self.bic, "d_max_um": self.d_max_um,
                "components": [c.to_dict() for c in self.components], "success": self.success}

    def report(self) -> str:
        lines = [f"[[{self.kind} mixture, {self.n_components} component(s)]]",
                 f"    classes {self.n}, parameters {self.n_params}, RSS {self.rss:.4g}, AIC {self.aic:.3f}, "
                 f"BIC {self.bic:.3f}"]
        for i, c in enumerate(self.components, 1):
            ps = ", ".join(f"{k} {v:.5g} +/- {c.stderr.get(k, float('nan')):.2g}" for k, v in c.params.items()
                           if k != "d_max_um")
            lines.append(f"    {i}: weight {c.weight:.4f} +/- {c.weight_se:.2g}; mode {c.mode_um:.4g} µm; {ps}")
        return "\n".join(lines)


@dataclass
class MixtureSelection:
    """The candidates for 1..K components and the one chosen by the information criterion."""

    criterion: str
    candidates: list[MixtureFit]
    best: MixtureFit

    def to_dict(self) -> dict:
        return {"criterion": self.criterion, "n_components": self.best.n_components,
                "best": self.best.to_dict(),
                "candidates": [{"n_components": c.n_components, "aic": c.aic, "bic": c.bic, "rss": c.rss}
                               for c in self.candidates]}

    def report(self) -> str:
        lines = [f"[[deconvolution: {self.best.n_components} component(s) chosen by {self.criterion.upper()}]]"]
        for c in self.candidates:
            lines.append(f"    K={c.n_components}: AIC {c.aic:.2f}  BIC {c.bic:.2f}  RSS {c.rss:.3g}")
        return "\n".join(lines) + "\n" + self.best.report()


# ----------------------------------------------------------------------------------------- components

def _component_cdf_diff(kind, edges, p) -> np.ndarray:
    if kind == "lognormal":
        with np.errstate(divide="ignore"):
            z = (np.log(np.maximum(edges, 1e-300)) - p["mu"]) / p["s"]
        F = ndtr(z)
        F[edges <= 0] = 0.0
    else:
        z = np.clip(edges / p["d_max_um"], 0.0, 1.0)
        F = betainc(p["e_a"] + 1.0, p["e_b"] + 1.0, z)
    return np.diff(F)


def _weights(v):
    """Stick-breaking: v_1..v_{K-1} in [0, 1] -> K weights on the simplex."""
    w, rest = [], 1.0
    for vk in v:
        w.append(rest * vk)
        rest *= 1.0 - vk
    w.append(rest)
    return np.asarray(w)


def _weights_jacobian(v):
    K = len(v) + 1
    J = np.zeros((K, len(v)))
    for i in range(len(v)):
        for k in range(K):
            eps = 1e-7
            vp = np.array(v, float)
            vp[i] = min(vp[i] + eps, 1.0)
            vm = np.array(v, float)
            vm[i] = max(vm[i] - eps, 0.0)
            J[k, i] = (_weights(vp)[k] - _weights(vm)[k]) / (vp[i] - vm[i])
    return J


def _residual_scale(y, weighting: str) -> np.ndarray:
    """Residual divisor per class: 1 (``"none"``), or the class fraction itself floored at 1 % of the largest
    (``"relative"``: errors proportional to the signal, as multiplicative measurement noise gives)."""
    if weighting == "none":
        return np.ones_like(y)
    if weighting == "relative":
        return np.maximum(y, 1e-2 * y.max())
    raise InputError("unknown weighting", field="weighting", expected="'none' or 'relative'", got=weighting)


def _fit_once(kind, edges, y, K, start, d_max, fit_d_max, scale=1.0):
    import lmfit  # heavy: loaded when a fit runs

    P = lmfit.Parameters()
    for k in range(K):
        if kind == "lognormal":
            P.add(f"mu{k}", value=start[k][0])
            P.add(f"s{k}", value=start[k][1], min=1e-3, max=5.0)
        else:
            P.add(f"ea{k}", value=start[k][0], min=0.0, max=2000.0)
            P.add(f"eb{k}", value=start[k][1], min=0.0, max=2000.0)
    for k in range(K - 1):
        P.add(f"v{k}", value=1.0 / (K - k), min=0.0, max=1.0)
    if kind == "beta":
        P.add("d_max", value=d_max, min=edges[edges > 0][0] if fit_d_max else None, vary=bool(fit_d_max))
        if fit_d_max:
            P["d_max"].min = 0.5 * d_max
            P["d_max"].max = 2.0 * d_max

    def unpack(p):
        comps = []
        for k in range(K):
            if kind == "lognormal":
                comps.append({"mu": p[f"mu{k}"].value, "s": p[f"s{k}"].value})
            else:
                comps.append({"e_a": p[f"ea{k}"].value, "e_b": p[f"eb{k}"].value, "d_max_um": p["d_max"].value})
        v = [p[f"v{k}"].value for k in range(K - 1)]
        return comps, v

    # a finite-difference Jacobian moves one parameter at a time, so most components come back with the values
    # of the last call: their class fractions are remembered (the same arrays, so the fit is bit for bit the same)
    cache: dict = {}

    def component(c):
        key = tuple(c.values())
        f = cache.get(key)
        if f is None:
            if len(cache) > 512:
                cache.clear()
            f = cache[key] = _component_cdf_diff(kind, edges, c)
        return f

    def resid(p):
        comps, v = unpack(p)
        w = _weights(v)
        m = sum(wk * component(c) for wk, c in zip(w, comps))
        return (m - y) / scale

    with warnings.catch_warnings():
        # an ill-determined parameter gets stderr NaN; lmfit warns about the sqrt of a negative variance
        warnings.simplefilter("ignore", RuntimeWarning)
        out = lmfit.minimize(resid, P, method="least_squares")
        try:
            out2 = lmfit.minimize(resid, out.params, method="leastsq")
            if np.sum(out2.residual ** 2) <= np.sum(out.residual ** 2) * (1 + 1e-9):
                out = out2
        except (ValueError, np.linalg.LinAlgError):
            pass
    return out, unpack


def _starts(kind, psd: PSD, K, d_max):
    """Start values: component locations from the PSD's modes, then from quantiles; a few widths."""
    locs = modes(psd, min_relative_height=0.01, min_prominence=0.0, smoothing=0.0)[:K]  # every local maximum as a start
    quant = [percentile(psd, 100 * (k + 0.5) / K, "log") for k in range(K)]
    loc_sets = []
    if len(locs) == K:
        loc_sets.append(sorted(locs))
    loc_sets.append(sorted(quant))
    if len(locs) >= 1 and len(locs) < K:
        loc_sets.append(sorted(locs + quant[: K - len(locs)]))
    out = []
    if kind == "lognormal":
        for L in loc_sets:
            for s in (0.3, 0.7):
                out.append([(np.log(max(x, 1e-9)), s) for x in L])
    else:
        for L in loc_sets:
            for conc in (8.0, 30.0, 80.0):
                st = []
                for x in L:
                    z = min(max(x / d_max, 1e-3), 0.99)
                    st.append((z * conc, (1 - z) * conc))
                out.append(st)
    return out


def fit_mixture(psd: PSD, n_components: int, kind: str = "lognormal", d_max_um: float | None = None,
                fit_d_max: bool = False, weighting: str = "none") -> MixtureFit:
    """Fit a K-component mixture to the class fractions of ``psd``.

    Parameters
    ----------
    psd : PSD
        Any basis; the mixture describes the fractions in that basis (mass/volume for the debris PSD).
    n_components : int
    kind : {"lognormal", "beta"}
    d_max_um : float, optional
        Upper limit of the beta components (thesis: 80 µm). Default: the upper edge of the last non-empty class.
        The PSD is truncated at d_max and renormalised first (Sec. 6.2.7.3 rule).
    fit_d_max : bool
        Also fit d_max (beta only).
    weighting : {"none", "relative"}
        Unweighted least squares, or residuals divided by the class fraction (floored at 1 % of the largest):
        the right choice when the measurement error is proportional to the signal. RSS, AIC and BIC are of the
        (weighted) residuals.
    """
    if kind not in KINDS:
        raise InputError("unknown mixture kind", field="kind", expected=" or ".join(KINDS), got=kind)
    K = int(n_components)
    if K < 1:
        raise InputError("need at least one component", field="n_components", expected=">= 1", got=K)
    if kind == "beta":
        if d_max_um is None:
            last = np.nonzero(psd.fractions > 0)[0][-1]
            d_max_um = float(psd.edges_um[last + 1])
        psd = truncate(psd, d_max_um)
    edges, y = psd.edges_um, psd.fractions
    n = y.size
    n_params = (3 * K - 1) + (1 if (kind == "beta" and fit_d_max) else 0)
    if n <= n_params + 1:
        raise InputError(f"too few size classes for {K} components", field="n_components",
                         expected=f"more than {n_params + 1} classes", got=n)
    best = None
    scale = _residual_scale(y, weighting)
    for st in _starts(kind, psd, K, d_max_um or 0.0):
        out, unpack = _fit_once(kind, edges, y, K, st, d_max_um, fit_d_max, scale)
        rss = float(np.sum(out.residual ** 2))
        if best is None or rss < best[0]:
            best = (rss, out, unpack)
    rss, out, unpack = best
    comps, v = unpack(out.params)
    w = _weights(v)
    # standard errors of the weights by the delta method through the stick-breaking map
    vnames = [f"v{k}" for k in range(K - 1)]
    w_se = np.full(K, np.nan)
    if out.covar is not None and K > 1:
        names = out.var_names
        idx = [names.index(nm) for nm in vnames]
        Cv = out.covar[np.ix_(idx, idx)]
        J = _weights_jacobian(v)
        w_se = np.sqrt(np.maximum(np.diag(J @ Cv @ J.T), 0.0))
    elif K == 1:
        w_se = np.zeros(1)
    components = []
    for k, c in enumerate(comps):
        if kind == "lognormal":
            se = {"mu": out.params[f"mu{k}"].stderr, "s": out.params[f"s{k}"].stderr}
        else:
            se = {"e_a": out.params[f"ea{k}"].stderr, "e_b": out.params[f"eb{k}"].stderr,
                  "d_max_um": out.params["d_max"].stderr if fit_d_max else 0.0}
        se = {a: (float(b) if b is not None else float("nan")) for a, b in se.items()}
        components.append(MixtureComponent(kind, float(w[k]), float(w_se[k]), {a: float(b) for a, b in c.items()},
                                           se))
    components.sort(key=lambda c: c.mode_um)
    aic, bic = ls_information(rss, n, n_params)
    return MixtureFit(kind, components, rss, n, n_params, aic, bic, d_max_um if kind == "beta" else None,
                      list(out.var_names), out.covar, bool(out.success))


MIN_COMPONENT_WEIGHT = 0.01


def deconvolve(psd: PSD, kind: str = "lognormal", max_components: int = 4, criterion: str = "bic",
               d_max_um: float | None = None, fit_d_max: bool = False, weighting: str = "none",
               min_weight: float = MIN_COMPONENT_WEIGHT) -> MixtureSelection:
    """Fit 1..max_components and choose the number of components by ``criterion`` ("bic" or "aic").

    A candidate with a component carrying less than ``min_weight`` of the mass (default 1 %) is not preferred
    over fewer components: on PSDs with measurement noise the information criterion alone buys such slivers
    (docs/decisions.md: with 2 % multiplicative noise on the thesis two-beta debris PSD, BIC alone picks 3-4
    components in about half of the replicates; with the 1 % floor, 29 of 32 replicates return the two betas).
    """
    if criterion not in ("aic", "bic"):
        raise InputError("unknown information criterion", field="criterion", expected="aic or bic", got=criterion)
    cands = []
    for K in range(1, max_components + 1):
        try:
            cands.append(fit_mixture(psd, K, kind, d_max_um, fit_d_max, weighting))
        except InputError:
            break
    if not cands:
        raise InputError("no mixture could be fitted", expected="a PSD with enough classes")
    usable = [c for c in cands if all(comp.weight >= min_weight for comp in c.components)] or cands[:1]
    best = min(usable, key=lambda c: getattr(c, criterion))
    return MixtureSelection(criterion, cands, best)
