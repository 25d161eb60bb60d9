"""Kernel-parameter draws from their fitted joint distribution, for predictions with uncertainty.

Each kernel the PBM uses carries (in ``kernels.json``) its covariance matrix over some of its parameters. A draw
takes, independently per kernel (a kernel file has no covariance between kernels), a multivariate normal vector

    θ ~ N(θ̂, Σ)                     on the linear scale (exponents, weights), or
    ln θ ~ N(ln θ̂, Σ / (θ̂ θ̂ᵀ))     on the log scale for a parameter that must stay positive

(the delta-method covariance of ln θ; the median of the draws is then θ̂ and no draw leaves the physical range).
Parameters outside the covariance stay at their fitted values. A kernel without covariance is run fixed and
named (:attr:`KernelDistribution.fixed`). The draws are then bound to the PBM's constants through each kernel
type's PBM binding (:func:`labreduce.pbm.kernels.from_kernel_set`), exactly as the central values are.

Seeds: sample ``i`` of seed ``S`` uses the ``i``-th child of ``numpy.random.SeedSequence(S)``, so a sample's draw
depends on (S, i) only: not on the number of samples, workers or the order in which they finish.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from labreduce import kernels as kmod
from labreduce.core.errors import InputError
from labreduce.kernels.spec import POSITIVE
from labreduce.kernels.types import TYPES
from labreduce.pbm.kernels import AttritionKernels, chosen_kernels, from_kernel_set, thesis_kernels

#: parameters that must stay positive though their type declares no bound: attrition indices and the magnitudes
#: of the negative intercepts (a draw below zero would mean negative attrition or no transition velocity)
POSITIVE_PARAMETERS = frozenset({"alpha_H_Kc2", "b_sp", "c_jet", "b_jet", "c_bb", "R_bb", "c_cyc", "b_cyc"})
PSD_TOLERANCE = -1e-8  # smallest eigenvalue of the correlation matrix still taken as PSD (kernels.check's value)


def must_stay_positive(ktype: str, name: str, value: float) -> bool:
    """Whether parameter ``name`` of a ``ktype`` kernel is drawn on the log scale (positive central value and
    either a declared positive bound or an attrition index / intercept magnitude)."""
    if not value > 0:
        return False
    if name in POSITIVE_PARAMETERS:
        return True
    kt = TYPES.get(ktype)
    spec = next((p for p in kt.params if p.name == name), None) if kt else None
    return spec is not None and spec.bound is POSITIVE


def check_covariances(doc: dict, file=None) -> None:
    """Refuse a kernel document whose covariance is not positive semi-definite, naming the kernel (exit 2)."""
    for i, k in enumerate(doc.get("kernels") or [] if isinstance(doc, dict) else []):
        cov = k.get("covariance") if isinstance(k, dict) else None
        if not isinstance(cov, dict) or not isinstance(cov.get("matrix"), list):
            continue
        try:
            a = np.asarray(cov["matrix"], float)
        except (TypeError, ValueError):
            continue  # malformed: the kernel file check names it
        if a.ndim != 2 or a.shape[0] != a.shape[1] or a.size == 0 or not np.all(np.isfinite(a)):
            continue
        name = k.get("name") or f"{k.get('type')}:{k.get('material')}"
        d = np.sqrt(np.where(np.diag(a) > 0, np.diag(a), 1.0))
        corr = 0.5 * (a + a.T) / np.outer(d, d)
        lam = float(np.min(np.linalg.eigvalsh(corr)))
        if np.any(np.diag(a) < 0) or lam < PSD_TOLERANCE:
            raise InputError(f"covariance of kernel '{name}' is not positive semi-definite (smallest eigenvalue of "
                             f"its correlation matrix {lam:.3g}); it cannot be sampled", file=file,
                             field=f"kernels[{i}].covariance.matrix", expected="a positive semi-definite matrix")


def load_kernel_file(path) -> "kmod.KernelSet":
    """Read a kernel file for sampling: its covariances are checked first (naming the kernel), then the file."""
    path = Path(path)
    doc = kmod.read_document(path)
    check_covariances(doc, file=path)
    return kmod.from_dict(doc, file=path)


@dataclass
class VariedKernel:
    """The sampled part of one kernel: its covariance parameters, on their scales."""

    name: str
    type: str
    params_si: dict
    names: list
    log: np.ndarray  # True where the parameter is drawn on the log scale
    mean: np.ndarray  # central values on the drawing scale
    cov: np.ndarray  # covariance on the drawing scale

    def draw(self, rng: np.random.Generator) -> dict:
        z = rng.multivariate_normal(self.mean, self.cov, method="eigh")
        v = np.where(self.log, np.exp(z), z)
        return {**self.params_si, **{n: float(x) for n, x in zip(self.names, v)}}

    def relative_sd(self) -> dict:
        """Relative standard deviation of each sampled parameter (σ of ln θ on the log scale)."""
        sd = np.sqrt(np.diag(self.cov))
        return {n: float(s if lg else s / abs(m) if m else np.inf) for n, s, lg, m in
                zip(self.names, sd, self.log, self.mean)}


@dataclass
class KernelDistribution:
    """The joint distribution of the PBM's kernel constants: varied kernels, fixed kernels, the base constants.

    ``draw(i, seed)`` gives the :class:`~labreduce.pbm.kernels.AttritionKernels` of sample ``i``."""

    base: AttritionKernels
    varied: list = field(default_factory=list)
    fixed: list = field(default_factory=list)  # (kernel name, reason)
    entries: list = field(default_factory=list)  # (name, type, params_si) of every chosen kernel
    source: str = ""

    @property
    def central(self) -> AttritionKernels:
        return self._bind({name: p for name, _, p in self.entries})

    def _bind(self, params_by_name: dict) -> AttritionKernels:
        items = [{"type": t, "parameters": {n: {"value": v} for n, v in params_by_name[name].items()}}
                 for name, t, _ in self.entries]
        k, _ = from_kernel_set(items, base=self.base)
        return k

    def draw(self, index: int, seed: int) -> AttritionKernels:
        """The kernel constants of sample ``index`` (its own child seed of ``SeedSequence(seed)``)."""
        rng = np.random.default_rng(sample_seed(seed, index))
        params = {name: p for name, _, p in self.entries}
        for vk in self.varied:
            params[vk.name] = vk.draw(rng)
        return self._bind(params)

    def describe(self) -> dict:
        return {"source": self.source,
                "varied": [{"kernel": v.name, "parameters": v.names,
                            "scale": ["log" if lg else "linear" for lg in v.log],
                            "relative_sd": v.relative_sd()} for v in self.varied],
                "fixed": [{"kernel": n, "reason": r} for n, r in self.fixed]}


def sample_seed(seed: int, index: int) -> np.random.SeedSequence:
    """The seed of sample ``index``: child ``index`` of ``SeedSequence(seed)`` (the same as
    ``SeedSequence(seed).spawn(index + 1)[index]``, without spawning the others)."""
    return np.random.SeedSequence(int(seed), spawn_key=(int(index),))


def _varied(k) -> VariedKernel | None:
    names, cov = k.covariance_si
    p = k.params_si
    if not names:
        return None
    v = np.array([p[n] for n in names], float)
    log = np.array([must_stay_positive(k.type, n, x) for n, x in zip(names, v)])
    scale = np.where(log, v, 1.0)
    return VariedKernel(k.name, k.type, dict(p), list(names), log, np.where(log, np.log(np.where(log, v, 1.0)), v),
                        cov / np.outer(scale, scale))


def distribution(ks, material: str | None = None, kernel_set: str = "table6-4",
                 source: str = "") -> KernelDistribution:
    """The :class:`KernelDistribution` of a kernel set (``None``: the thesis set of ``kernel_set``, fixed)."""
    base = thesis_kernels(kernel_set)
    if ks is None:
        return KernelDistribution(base, [], [("thesis " + kernel_set, "thesis values carry no covariance")], [],
                                  source or f"thesis {kernel_set}")
    dist = KernelDistribution(base, source=source)
    for k in chosen_kernels(ks, material):
        dist.entries.append((k.name, k.type, dict(k.params_si)))
        vk = _varied(k) if k.covariance is not None else None
        if vk is None:
            se = [n for n, s in k.standard_errors().items() if s]
            dist.fixed.append((k.name, "no covariance" + (f" (standard errors of {', '.join(se)} not used: "
                                                         "correlations unknown)" if se else "")))
        else:
            dist.varied.append(vk)
    return dist


__all__ = ["KernelDistribution", "VariedKernel", "check_covariances", "chosen_kernels", "distribution",
           "load_kernel_file", "must_stay_positive", "sample_seed"]
