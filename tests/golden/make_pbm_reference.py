"""Write tests/golden/pbm_reference_648b334.npz from the tree on PYTHONPATH. It was written with commit 648b334,
the code before the PBM was split into units; tests/test_pbm_units.py compares every array exactly.

    PYTHONPATH=<old tree> python tests/golden/make_pbm_reference.py tests/golden/pbm_reference_648b334.npz
"""
import sys
from importlib import resources

import numpy as np

from labreduce import pbm

#: name: (case, simulation overrides, run options); "two" is the packaged two-cyclone flowsheet
RUNS = {
    "cfb3_thesis": ("cfb-3", {}, dict(scheme="thesis", dt=0.5, t_days=0.005)),
    "cfb3_fast": ("cfb-3", {}, dict(scheme="fast", dt=60.0, t_days=1.0)),
    "cfb3_segment_subtract": ("cfb-3", {"hydrodynamics": "segment", "subtract_intercepts": True},
                              dict(scheme="thesis", dt=0.5, t_days=0.005)),
    "fb2_fast_short_dt": ("fb-2", {}, dict(scheme="fast", dt=0.5, t_days=0.005)),
    "validation_fast": ("validation", {}, dict(scheme="fast", dt=60.0, t_days=20.0)),
    "two_cyclones_thesis": ("two", {}, dict(scheme="thesis", t_days=0.005)),
}


def arrays(key: str) -> dict:
    """Run ``RUNS[key]`` and return its outputs as arrays (every k-th series row keeps the file small)."""
    case, ov, kw = RUNS[key]
    if case == "two":
        cfg = pbm.load_config(str(resources.files("labreduce.pbm") / "data" / "cfb_two_cyclones.toml"))
    else:
        cfg = pbm.build_case(case, **ov)
    r = pbm.run_config(cfg, **kw)
    return {"series": r.series[::max(1, len(r.series) // 200)], "bed_m": r.bed_m, "bed_n": r.bed_n,
            "holdups": np.array(list(r.holdups.values())),
            "scalars": np.array([r.steps, r.t_end_s, r.mass_makeup, r.mass_lost, r.n_makeups,
                                 *r.attrition.values(), *r.guard_counts.values()], float),
            "makeups": np.array(r.makeups, float).reshape(-1, 2)}


if __name__ == "__main__":
    np.savez_compressed(sys.argv[1], **{f"{k}.{n}": a for k in RUNS for n, a in arrays(k).items()})
