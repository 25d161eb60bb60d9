"""Numerics of a PBM run: the named presets and the discretisation-error estimate every run reports (issue 20).

Presets (``simulation.numerics`` or ``pbm run --numerics``)
-----------------------------------------------------------
``thesis``
    The configuration's numerics as written; for the named cases Table 6-4's: 490 equal classes on [0, 735 µm],
    the thesis's explicit Euler, the case's Δt. Bit-identical to labreduce before issue 20.
``converged``
    A first class [0, 0.2 µm] and geometric classes up to d_max (:data:`CONVERGED`), the fast scheme
    (exact exponential erosion and entrainment), Δt = :data:`CONVERGED` ``dt_s``. Benchmarked against
    Richardson-extrapolated references in ``benchmarks/pbm_convergence.py`` (docs/pbm.md): within 0.5 % on bed
    d32, d43, mass lost and the make-up times of the thesis cases.

Discretisation error
--------------------
:func:`estimate` runs a companion on every other class edge (half the classes; same scheme and Δt) and reports,
per metric, |q_N − q_N/2| / (2^p − 1) with p = 1: the Richardson estimate of q_N's error for first-order
convergence, and an upper bound for faster convergence (the geometric grid shows p ≈ 2-3). A different number of
make-ups makes the make-up error infinite.
"""
from __future__ import annotations

import math
import numpy as np

from labreduce.core.errors import Flag, InputError

#: the converged preset: geometric grid (first edge d_min_um), class count, fast scheme at dt_s
CONVERGED = {"grid": "geometric", "n_classes": 200, "d_min_um": 0.2, "scheme": "fast", "dt_s": 600.0}
#: estimated relative error above which a run is flagged (``--strict``: exit 3)
ERROR_TOLERANCE = 0.005
METRICS = ("bed_d32_um", "bed_d43_um", "mass_lost_kg", "makeup_times")
PRESETS = ("thesis", "converged")


def apply(cfg, numerics: str | None) -> None:
    """Set the numerics of a validated flowsheet ``cfg`` in place: ``"converged"`` (the preset, replacing the
    grid, class count, scheme and Δt), ``"thesis"`` (as written) or None (leave them as they are: a file's own
    ``simulation.numerics`` was applied when it was parsed)."""
    if numerics is None:
        return
    if numerics not in PRESETS:
        raise InputError("unknown numerics", field="simulation.numerics", got=numerics,
                         expected=" or ".join(PRESETS))
    cfg.simulation["numerics"] = numerics
    if numerics == "converged":
        cfg.simulation.update(CONVERGED)
        cfg.simulation["edges_um"] = None


def preset_defaults(sim: dict, given) -> None:
    """At parse time: ``simulation.numerics = "converged"`` fills the preset's values the file does not give."""
    if sim.get("numerics") == "converged":
        for k, v in CONVERGED.items():
            if k not in given:
                sim[k] = v


def metrics(res) -> dict:
    """The four work-precision metrics of a :class:`~labreduce.pbm.results.PBMResult`."""
    return {"bed_d32_um": res.bed_d32_um, "bed_d43_um": res.bed_d43_um, "mass_lost_kg": res.mass_lost,
            "makeup_times": [t for t, _ in res.makeups]}


def relative_errors(fine: dict, coarse: dict, order: float = 1.0) -> dict:
    """Richardson estimate of the error of ``fine`` from the run on half its classes, per metric."""
    scale = 2.0 ** order - 1.0
    out = {}
    for k in METRICS[:3]:
        a, b = fine[k], coarse[k]
        out[k] = abs(a - b) / abs(a) / scale if a else (0.0 if a == b else math.inf)
    ta, tb = fine["makeup_times"], coarse["makeup_times"]
    if len(ta) != len(tb):
        out["makeup_times"] = math.inf
    else:
        out["makeup_times"] = max((abs(x - y) / x / scale for x, y in zip(ta, tb)), default=0.0)
    return out


def coarse_edges(edges: np.ndarray) -> np.ndarray:
    """Every other class edge (the last kept): the companion grid with half the classes (at least 2)."""
    e = edges[::2]
    if e[-1] != edges[-1]:
        e = np.append(e, edges[-1])
    if len(e) < 3:
        e = np.array([edges[0], edges[len(edges) // 2], edges[-1]])
    return e


def summary(errors: dict, n_fine: int, n_coarse: int, tolerance: float = ERROR_TOLERANCE) -> dict:
    """The JSON block of a run's discretisation-error estimate."""
    worst = max(errors.values())
    return {"method": f"companion run on every other class edge ({n_coarse} classes), Richardson with p = 1",
            "n_classes": n_fine, "n_classes_companion": n_coarse,
            "relative_error": {k: (None if math.isinf(v) else v) for k, v in errors.items()},
            "different_makeup_count": math.isinf(errors["makeup_times"]),
            "worst": None if math.isinf(worst) else worst, "tolerance": tolerance,
            "within_tolerance": worst <= tolerance}


def flag(est: dict) -> Flag | None:
    """A warning when the estimated discretisation error exceeds the tolerance (``--strict``: exit 3)."""
    if est["within_tolerance"]:
        return None
    worst = "a different number of make-ups" if est["worst"] is None else f"{100 * est['worst']:.2g} %"
    return Flag("discretisation_error", "numerics",
                f"estimated discretisation error {worst} exceeds {100 * est['tolerance']:g} % with "
                f"{est['n_classes']} classes (companion with {est['n_classes_companion']}): use --numerics "
                "converged or more classes", "warning")
