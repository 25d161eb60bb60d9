"""Make-up unit: restores the reference inventory with fresh material of the initial PSD once the loss since
the last make-up reaches the tolerance (thesis §6.3.3, Tables 6-5/6-6: 0.5 % of the bed mass)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit


class MakeupParams(NamedTuple):
    """m_ref: reference inventory [kg]; tolerance: loss fraction of m_ref that triggers a make-up; enabled:
    tolerance below 1; x0: mass fractions of the make-up material per class."""

    m_ref: float
    tolerance: float
    enabled: bool
    x0: np.ndarray


def parameters(model) -> MakeupParams:
    """:class:`MakeupParams` of a :class:`~labreduce.pbm.model.Model`."""
    tol = float(model.cfg.makeup["tolerance"])
    return MakeupParams(float(model.cfg.initial_psd["mass_kg"]), tol, tol < 1.0, model.x0)


@njit(cache=True)
def step(p, bed_m, bed_n, mid, made_up, lost):
    """Add the deficit m_ref − (m_ref + made_up − lost) [kg] to the bed when it reaches the tolerance.

    Returns the mass added [kg] (0.0 when none)."""
    if not p.enabled:
        return 0.0
    m_sys = p.m_ref + made_up - lost
    deficit = p.m_ref - m_sys
    if deficit >= p.tolerance * p.m_ref and deficit > 0.0:
        x0 = p.x0
        for i in range(bed_m.shape[0]):
            if x0[i] > 0.0:
                dm = deficit * x0[i]
                bed_m[i] += dm
                bed_n[i] += dm / (mid[i] * mid[i] * mid[i])
        return deficit
    return 0.0
