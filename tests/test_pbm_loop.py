"""The fast circulation loop in one quasi-steady pass per step (opt-in ``simulation.loop = "single_pass"``)
against the default sub-cycled loop (docs/pbm.md "Speed")."""
from __future__ import annotations

import pytest

from labreduce import pbm
from labreduce.core.errors import InputError
from labreduce.pbm import numerics
from labreduce.pbm.model import build, run


def _run(case: str, loop: str, days: float):
    cfg = pbm.build_case(case)
    numerics.apply(cfg, "converged")
    cfg.simulation["loop"] = loop
    return run(build(cfg), t_days=days)


def test_default_loop_is_subcycled_and_unknown_is_refused():
    assert pbm.build_case("cfb-3").simulation["loop"] == "subcycled"
    raw = pbm.get_case("cfb-3")
    raw.setdefault("simulation", {})["loop"] = "implicit"
    with pytest.raises(InputError) as e:
        pbm.parse(raw)
    assert e.value.field == "simulation.loop"


def test_single_pass_agrees_with_subcycled_within_the_converged_tolerance():
    """cfb-3, 1 day at the converged preset: the single pass is within the preset's stated 0.5 % of the sub-cycled
    loop on bed d32, d43 and mass lost (measured: 0.17 %, 0.004 %, 0.21 %), with mass exact."""
    ref = _run("cfb-3", "subcycled", 1.0)
    new = _run("cfb-3", "single_pass", 1.0)
    tol = numerics.ERROR_TOLERANCE
    for k in ("bed_d32_um", "bed_d43_um", "mass_lost_kg"):
        a, b = numerics.metrics(new)[k], numerics.metrics(ref)[k]
        assert abs(a - b) <= tol * abs(b), k
    assert new.mass_balance_rel_error < 1e-9 and new.steps == ref.steps
