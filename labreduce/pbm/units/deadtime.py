"""Dead-time unit: the FIFO delay line of the freeboard, each cyclone and each recycle leg (Heaviside delays,
thesis Eqs 6-26 to 6-29).

A line delays by D = τ/Δt = n + f steps: a slug entering at step k leaves (1 − f) at step k + n and f at step
k + n + 1 (mean delay exactly τ, mass exact). With the fast scheme a line whose τ is shorter than Δt (or a loop
run quasi-steady) holds τ × its inflow rate instead. Content still in transit at a schedule change is moved to the
line's carry and released with its next outflow, so mass is conserved exactly.

All lines of a flowsheet share one :class:`DelayLines` record of arrays indexed by line (the flowsheet numbers
them); ``D`` and ``frac`` are floats, ``lag``, ``head`` and ``quasi_steady`` integers.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


class DelayLines(NamedTuple):
    """State and timing of every delay line (first index: line).

    buf_m, buf_n : ring buffers [line, slot, class] of mass [kg] and number proxy; lag : whole steps n;
    frac : fractional step f; D : τ/Δt; head : ring position; quasi_steady : 1 where the line holds τ × inflow;
    hold : mass held [kg]; qs_m, qs_n : quasi-steady hold-up [line, class]; carry_m, carry_n : content carried over
    a schedule change [line, class].
    """

    buf_m: np.ndarray
    buf_n: np.ndarray
    lag: np.ndarray
    head: np.ndarray
    quasi_steady: np.ndarray
    frac: np.ndarray
    D: np.ndarray
    hold: np.ndarray
    qs_m: np.ndarray
    qs_n: np.ndarray
    carry_m: np.ndarray
    carry_n: np.ndarray


def delay_lines(n_lines: int, slots: int, ne: int) -> DelayLines:
    """Empty delay lines: ``slots`` ring positions of ``ne`` classes each."""
    return DelayLines(np.zeros((n_lines, slots, ne)), np.zeros((n_lines, slots, ne)), np.zeros(n_lines, np.int64),
                      np.zeros(n_lines, np.int64), np.zeros(n_lines, np.int64), np.zeros(n_lines),
                      np.zeros(n_lines), np.zeros(n_lines), np.zeros((n_lines, ne)), np.zeros((n_lines, ne)),
                      np.zeros((n_lines, ne)), np.zeros((n_lines, ne)))


@njit(cache=True)
def step(u, in_m, in_n, out_m, out_n, lines, ne, dsc):
    """Advance line ``u`` by one step: push (in_m, in_n), write its outflow into (out_m, out_n).

    ``dsc`` is the number of sub-cycles per step: a quasi-steady line holds D × dsc × its sub-cycle inflow, which
    is τ × its inflow rate."""
    tot_in = 0.0
    tot_out = 0.0
    if lines.quasi_steady[u] == 1:  # quasi-steady hold-up: holds D x inflow (D = tau/dt; dsc = sub-cycles per step)
        D = lines.D[u] * dsc
        qs_m = lines.qs_m
        qs_n = lines.qs_n
        for i in range(ne):
            pm = qs_m[u, i] + in_m[i]
            pn = qs_n[u, i] + in_n[i]
            tot_in += in_m[i]
            h = D * in_m[i]
            if h > pm:
                h = pm
            if pm > 0.0:
                keep = h / pm
            else:
                keep = 0.0
            out_m[i] = pm - h
            out_n[i] = pn * (1.0 - keep)
            qs_m[u, i] = h
            qs_n[u, i] = pn * keep
            tot_out += out_m[i]
    else:
        buf_m = lines.buf_m
        buf_n = lines.buf_n
        L = buf_m.shape[1]
        n = lines.lag[u]
        f = lines.frac[u]
        p = (lines.head[u] + 1) % L
        lines.head[u] = p
        a = (p - n) % L
        b = (p - n - 1) % L
        for i in range(ne):
            buf_m[u, p, i] = in_m[i]
            buf_n[u, p, i] = in_n[i]
            tot_in += in_m[i]
        for i in range(ne):
            om = (1.0 - f) * buf_m[u, a, i] + f * buf_m[u, b, i]
            on = (1.0 - f) * buf_n[u, a, i] + f * buf_n[u, b, i]
            buf_m[u, b, i] = 0.0
            buf_n[u, b, i] = 0.0
            out_m[i] = om
            out_n[i] = on
            tot_out += om
    cm = lines.carry_m
    cn = lines.carry_n
    if cm[u, 0] >= 0.0:  # content carried over a schedule change leaves with this outflow
        for i in range(ne):
            if cm[u, i] > 0.0:
                out_m[i] += cm[u, i]
                out_n[i] += cn[u, i]
                tot_out += cm[u, i]
                cm[u, i] = 0.0
                cn[u, i] = 0.0
    lines.hold[u] += tot_in - tot_out


def inventory(u: int, lines: DelayLines) -> float:
    """Mass held by line ``u`` [kg]: lags 0..n−1 in full, lag n by its fraction f, plus its carry."""
    if lines.quasi_steady[u] == 1:
        return float(lines.qs_m[u].sum() + lines.carry_m[u].sum())
    L = lines.buf_m.shape[1]
    n, p = int(lines.lag[u]), int(lines.head[u])
    f = float(lines.frac[u])
    tot = 0.0
    for lag in range(n):
        tot += lines.buf_m[u, (p - lag) % L].sum()
    tot += f * lines.buf_m[u, (p - n) % L].sum()
    return float(tot + lines.carry_m[u].sum())


def _pending(u: int, lines: DelayLines):
    """(mass, number) per class still in transit in line ``u``."""
    if lines.quasi_steady[u] == 1:
        return lines.qs_m[u].copy(), lines.qs_n[u].copy()
    L = lines.buf_m.shape[1]
    n, p = int(lines.lag[u]), int(lines.head[u])
    f = float(lines.frac[u])
    pm = np.zeros(lines.buf_m.shape[2])
    pn = np.zeros(lines.buf_m.shape[2])
    for lag in range(n):
        pm += lines.buf_m[u, (p - lag) % L]
        pn += lines.buf_n[u, (p - lag) % L]
    pm += f * lines.buf_m[u, (p - n) % L]
    pn += f * lines.buf_n[u, (p - n) % L]
    return pm, pn


def retime(lines: DelayLines, taus, dt: float, first: bool, all_quasi_steady: bool = False) -> None:
    """Set each line's D = τ/Δt for a new segment (``taus`` [s] in line order). Content still in transit is moved
    to the line's carry (released with its next outflow), so a schedule change conserves mass exactly; the timing
    of that content shifts by at most the old dead time, once per schedule change."""
    L = lines.buf_m.shape[1]
    for u, tau in enumerate(taus):
        D = tau / dt
        if not first:
            pm, pn = _pending(u, lines)
            lines.carry_m[u] += pm
            lines.carry_n[u] += pn
        lines.buf_m[u] = 0.0
        lines.buf_n[u] = 0.0
        lines.qs_m[u] = 0.0
        lines.qs_n[u] = 0.0
        if D < 1.0 or all_quasi_steady:
            lines.lag[u], lines.quasi_steady[u] = 0, 1
            lines.frac[u], lines.D[u] = 0.0, D
        else:
            n = min(int(math.floor(D + 1e-12)), L - 2)
            f = min(max(D - n, 0.0), 1.0)
            if f < 1e-12:
                f = 0.0
            lines.lag[u], lines.quasi_steady[u] = n, 0
            lines.frac[u], lines.D[u] = f, D
