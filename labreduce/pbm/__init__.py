"""Population balance model of particle attrition in a fluidised bed (FB) and circulating fluidised bed (CFB),
thesis Chapter 6: jet region, bubbling bed, entrainment, cyclones in series, recycle legs and make-up.

    from labreduce import pbm
    res = pbm.run_case("cfb-3", t_days=1)              # converged numerics; numerics="thesis" for Table 6-4's
    print(res.report())
"""
from __future__ import annotations

from labreduce.pbm.config import FlowsheetConfig, load_toml, parse
from labreduce.pbm.kernels import AttritionKernels, from_kernel_set, thesis_kernels
from labreduce.pbm.cases import case_names, get_case
from labreduce.pbm import numerics as numerics_mod
from labreduce.pbm.model import build, run, run_with_error_estimate


def load_config(path) -> FlowsheetConfig:
    """Read and validate a flowsheet TOML file."""
    return parse(load_toml(path), source=str(path))


def build_case(name: str, **overrides) -> FlowsheetConfig:
    """A named case as a validated flowsheet; ``overrides`` update the ``simulation`` section."""
    raw = get_case(name)
    raw["simulation"].update({k: v for k, v in overrides.items() if v is not None})
    return parse(raw)


def run_config(cfg: FlowsheetConfig, kernels: AttritionKernels | None = None, *, scheme=None, dt=None,
               t_days=None, n_classes=None, progress=None, kernel_source=None, numerics=None,
               error_estimate=False):
    """Build and run a flowsheet; returns a :class:`labreduce.pbm.results.PBMResult`.

    ``numerics``: ``"thesis"`` (the configuration's numerics as written), ``"converged"`` (geometric grid, fast
    scheme: :data:`labreduce.pbm.numerics.CONVERGED`) or None (the configuration's ``simulation.numerics``, else
    as written); ``scheme``, ``dt`` and ``n_classes`` given here override the preset. ``error_estimate``: also run
    the companion on half the classes and report the estimated discretisation error (``result.discretisation``).
    """
    numerics_mod.apply(cfg, numerics)
    m = build(cfg, kernels, n_classes=n_classes, kernel_source=kernel_source)
    if error_estimate:
        return run_with_error_estimate(m, scheme=scheme, dt=dt, t_days=t_days, progress=progress)
    return run(m, scheme=scheme, dt=dt, t_days=t_days, progress=progress)


def run_case(name: str, numerics: str = "converged", **kw):
    """Run a named case (``fb-1``…``fb-10``, ``cfb-1``…``cfb-12``, ``validation``), by default at converged
    numerics (``numerics="thesis"``: Table 6-4's 490 classes, thesis scheme, the case's Δt)."""
    return run_config(build_case(name), numerics=numerics, **kw)


__all__ = ["AttritionKernels", "FlowsheetConfig", "build_case", "case_names", "from_kernel_set", "get_case",
           "load_config", "parse", "run_case", "run_config", "thesis_kernels"]
