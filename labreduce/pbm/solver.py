"""Solver of the PBM (numba): advances the flowsheet a number of steps Δt, keeps the run accumulators and saves
interval averages to the time series (layouts in :mod:`labreduce.pbm.ledger`).

State per size class is a pair (mass m_i [kg], number proxy n_i = m_i/d_i³ [kg m⁻³]); the tracked mother size is
d_i = (m_i/n_i)^(1/3). Erosion lowers m at constant n (Eq 6-16: d³ scales with mass), so merging populations into
a class adds masses and numbers (number-conserving class averaging, the choice for the missing Eq 6-19). The
units and their order are in :mod:`labreduce.pbm.flowsheet`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from labreduce.pbm import flowsheet
from labreduce.pbm import ledger as L
from labreduce.pbm.units.classes import cbrt_pos


class Settings(NamedTuple):
    """dt: step [s]; ne: classes that can be entrained (the stream arrays' length); ncyc: cyclones in series;
    save_every: steps per saved interval."""

    dt: float
    ne: int
    ncyc: int
    save_every: int


class Outputs(NamedTuple):
    """acc: accumulators (``ledger.AC_*``/``AI_*``); flags: guard counters (``ledger.FL_*``); series: saved rows
    (``ledger.SERIES_COLUMNS``); makeup_t [s], makeup_m [kg]: the make-up log."""

    acc: np.ndarray
    flags: np.ndarray
    series: np.ndarray
    makeup_t: np.ndarray
    makeup_m: np.ndarray


@njit(cache=True)
def _save(out, bed_m, bed_n, lines, ncyc, tint):
    """Write one series row of interval averages over ``tint`` [s] and reset the interval sums."""
    acc = out.acc
    series = out.series
    k = int(acc[L.AC_NSAVE])
    if k < series.shape[0]:
        M = 0.0
        s1 = 0.0
        s2 = 0.0
        for i in range(bed_m.shape[0]):
            if bed_m[i] > 0.0:
                d = cbrt_pos(bed_m[i] / bed_n[i])
                M += bed_m[i]
                s1 += bed_m[i] / d
                s2 += bed_m[i] * d
        hf = lines.hold[flowsheet.FREEBOARD_LINE]
        hc = 0.0
        hr = 0.0
        for c in range(ncyc):
            hc += lines.hold[flowsheet.overflow_line(c)] + lines.hold[flowsheet.underflow_line(c)]
            hr += lines.hold[flowsheet.recycle_line(c)]
        series[k, 0] = acc[L.AC_T]
        series[k, 1] = M
        series[k, 2] = hf
        series[k, 3] = hc
        series[k, 4] = hr
        series[k, 5] = acc[L.AI_LOSS] / tint
        series[k, 6] = acc[L.AI_ELUT] / tint
        series[k, 7] = acc[L.AI_CIRC] / tint
        series[k, 8] = acc[L.AI_JET] / tint
        series[k, 9] = acc[L.AI_BB] / tint
        series[k, 10] = acc[L.AI_CYC] / tint
        series[k, 11] = acc[L.AI_CYC_UNDER] / acc[L.AI_CYC_FEED] if acc[L.AI_CYC_FEED] > 0 else np.nan
        series[k, 12] = acc[L.AI_MAKEUP]
        series[k, 13] = M / s1 * 1e6 if s1 > 0 else np.nan
        series[k, 14] = s2 / M * 1e6 if M > 0 else np.nan
        series[k, 15] = acc[L.AI_ELUT] / acc[L.AI_ELUT_S] * 1e6 if acc[L.AI_ELUT_S] > 0 else np.nan
        series[k, 16] = acc[L.AI_LOSS] / acc[L.AI_LOSS_S] * 1e6 if acc[L.AI_LOSS_S] > 0 else np.nan
        series[k, 17] = acc[L.AC_UMF]
        series[k, 18] = acc[L.AC_XJET]
        series[k, 19] = acc[L.AC_LOST]
        # mass-weighted mean size Σ m d / Σ m = D[4,3] of the stream (mass ∝ volume)
        series[k, 20] = acc[L.AI_ELUT_D] / acc[L.AI_ELUT] * 1e6 if acc[L.AI_ELUT] > 0 else np.nan
        series[k, 21] = acc[L.AI_LOSS_D] / acc[L.AI_LOSS] * 1e6 if acc[L.AI_LOSS] > 0 else np.nan
        acc[L.AC_NSAVE] += 1.0
    for a in range(L.AI_LOSS, L.AI_LOSS_S + 1):
        acc[a] = 0.0
    acc[L.AI_ELUT_D] = 0.0
    acc[L.AI_LOSS_D] = 0.0


@njit(cache=True)
def run_steps(nsteps, bed_m, bed_n, rfrac, lines, units, settings, grid, out):
    """Advance the flowsheet ``nsteps`` steps of ``settings.dt`` [s]. Mutates the state arrays, ``lines`` and
    ``out`` in place."""
    ne = settings.ne
    dt = settings.dt
    st = flowsheet.streams(ne)
    dsz = np.zeros(bed_m.shape[0])
    acc = out.acc
    for step in range(nsteps):
        flowsheet.transport(units, bed_m, bed_n, rfrac, lines, st, dsz, settings.ncyc, ne, grid, dt, acc, out.flags)
        acc[L.AC_T] += dt
        acc[L.AC_STEP] += 1.0
        flowsheet.make_up(units, bed_m, bed_n, grid.mid, acc, out.flags, out.makeup_t, out.makeup_m)
        if int(acc[L.AC_STEP]) % settings.save_every == 0:
            _save(out, bed_m, bed_n, lines, settings.ncyc, settings.save_every * dt)
    return 0
