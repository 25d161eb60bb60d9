"""The flowsheet: wires the units in the sequential-modular order of thesis §6.2 (Fig 6-3).

One step Δt: bed (hydrodynamics → jet and bubbling-bed erosion with reclassification → debris) → circulation
loop [entrainment → freeboard dead time → for each cyclone in series: attrition, separation, cyclone dead time of
both outlets, recycle-leg dead time of the underflow → back to the bed; the last overflow is lost] → make-up (after
the clock advances, see :mod:`labreduce.pbm.solver`).

In the fast scheme, when every hold-up is quasi-steady, the circulation loop runs as one pass per step carrying
the step's whole throughput (:func:`single_pass`, opt-in ``simulation.loop = "single_pass"``) or, by default
(``"subcycled"``), sub-cycled so that no class meets the freeboard more than once per sub-cycle (q ≤ 1).

Delay lines are numbered: 0 the freeboard; for cyclone c, 1 + 3c its overflow, 2 + 3c its underflow, 3 + 3c its
recycle leg.

Adding a unit: write ``units/<unit>.py`` (NamedTuple parameters, ``parameters(model, st, ...)``, njit ``step``),
wire its step into :func:`transport` / :func:`circulate` and its parameters into :class:`UnitParams` and
:func:`unit_parameters` here, and parse its ``[[units]]`` table in :mod:`labreduce.pbm.config`.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from labreduce.pbm import ledger as L
from labreduce.pbm.units import bed, cyclone, deadtime, freeboard, makeup
from labreduce.pbm.units.classes import cbrt_pos

FREEBOARD_LINE = 0


@njit(cache=True)
def overflow_line(c):
    """Delay line of cyclone c's overflow (gas outlet) dead time."""
    return 1 + 3 * c


@njit(cache=True)
def underflow_line(c):
    """Delay line of cyclone c's underflow (solids outlet) dead time."""
    return 2 + 3 * c


@njit(cache=True)
def recycle_line(c):
    """Delay line of cyclone c's recycle leg."""
    return 3 + 3 * c


def n_lines(ncyc: int) -> int:
    """Number of delay lines of a flowsheet with ``ncyc`` cyclones."""
    return 1 + 3 * ncyc


class UnitParams(NamedTuple):
    """Parameters of every unit for one schedule segment; ``cyclones`` has one record per cyclone in series (one
    idle record when there is none)."""

    bed: bed.BedParams
    freeboard: freeboard.FreeboardParams
    cyclones: tuple
    makeup: makeup.MakeupParams


class Streams(NamedTuple):
    """Work arrays of the streams between units (mass, number per class): s entrained, o freeboard outflow /
    cyclone feed, u underflow, w overflow, r recycle-leg feed, ret return to the bed."""

    s_m: np.ndarray
    s_n: np.ndarray
    o_m: np.ndarray
    o_n: np.ndarray
    u_m: np.ndarray
    u_n: np.ndarray
    w_m: np.ndarray
    w_n: np.ndarray
    r_m: np.ndarray
    r_n: np.ndarray
    ret_m: np.ndarray
    ret_n: np.ndarray


def unit_parameters(model, st, scheme: str, ne: int, u_mf_coefficient: float) -> UnitParams:
    """Every unit's parameters for the :class:`~labreduce.pbm.model.SegmentSetup` ``st``."""
    ncyc = len(model.cfg.cyclones)
    cyclones = tuple(cyclone.parameters(model, st, c, ne) for c in range(ncyc)) or (cyclone.idle(ne),)
    return UnitParams(bed.parameters(model, st, scheme, u_mf_coefficient), freeboard.parameters(model, st, scheme, ne),
                      cyclones, makeup.parameters(model))


def delay_times(st) -> list:
    """Dead times τ [s] of the delay lines in line order (Eqs 6-27 to 6-29)."""
    taus = [st.tau_freeboard]
    for c in range(len(st.tau_cyc)):
        taus += [st.tau_cyc[c], st.tau_cyc[c], st.tau_rec[c]]
    return taus


def holdups(cfg, bed_m, lines) -> dict:
    """Mass held by each unit [kg]: bed, freeboard, each cyclone (both outlets) and each recycle leg."""
    out = {"bed": float(bed_m.sum()), "freeboard": deadtime.inventory(FREEBOARD_LINE, lines)}
    for c, cyc in enumerate(cfg.cyclones):
        out[cyc["name"]] = (deadtime.inventory(overflow_line(c), lines) +
                            deadtime.inventory(underflow_line(c), lines))
        out[cfg.recycles[c]["name"]] = deadtime.inventory(recycle_line(c), lines)
    return out


@njit(cache=True)
def streams(ne):
    """Zeroed :class:`Streams` of ``ne`` classes."""
    return Streams(np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne),
                   np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne))


@njit(cache=True)
def loop_quasi_steady(exponential, ncyc, lines):
    """True when the fast scheme runs the whole circulation loop quasi-steady (every line holds τ × inflow)."""
    qs = exponential and ncyc > 0
    for u in range(lines.quasi_steady.shape[0]):
        if lines.quasi_steady[u] == 0:
            qs = False
    return qs


@njit(cache=True)
def step_bed(p, bed_m, bed_n, dsz, grid, dt, acc, flags):
    """Bed unit for one step: statistics, hydrodynamics, erosion and debris. Returns the bed mass [kg]."""
    M, d32 = bed.statistics(bed_m, bed_n, grid.mid, dsz)
    u_mf, x_jet, h_jet, h_bed, updated, clipped = bed.hydrodynamics(p, M, d32)
    if clipped:
        flags[L.FL_XJET_CLIP] += 1
    if updated:
        acc[L.AC_HJET] = h_jet
        acc[L.AC_HBED] = h_bed
    acc[L.AC_UMF] = u_mf
    acc[L.AC_XJET] = x_jet
    de_jet, de_bb, nsub, eroded = bed.erode(p, bed_m, bed_n, dsz, grid.edges3, u_mf, x_jet, dt)
    flags[L.FL_SUBSTEP] += nsub
    if eroded:
        bed.add_debris(p, bed_m, bed_n, grid, de_jet + de_bb, x_jet)
    acc[L.AC_ATT_JET] += de_jet
    acc[L.AC_ATT_BB] += de_bb
    acc[L.AI_JET] += de_jet
    acc[L.AI_BB] += de_bb
    return M


@njit(cache=True)
def circulate(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, dts, dsc, loop_qs, ne, grid, acc, flags):
    """One pass of the circulation loop over ``dts`` [s]: entrainment, freeboard, cyclones in series with their
    recycle legs, loss and return to the bed."""
    e_tot, e_s, e_d, nclip = freeboard.entrain(units.freeboard, bed_m, bed_n, rfrac, Mb, dts, loop_qs,
                                               st.s_m, st.s_n, ne)
    flags[L.FL_ENTR_CLIP] += nclip
    acc[L.AI_ELUT] += e_tot
    acc[L.AI_ELUT_S] += e_s
    acc[L.AI_ELUT_D] += e_d
    deadtime.step(FREEBOARD_LINE, st.s_m, st.s_n, st.o_m, st.o_n, lines, ne, dsc)
    for i in range(ne):
        st.ret_m[i] = 0.0
        st.ret_n[i] = 0.0
    for c in range(ncyc):
        feed, under, de_c, nclip = cyclone.step(units.cyclones[c], st.o_m, st.o_n, st.u_m, st.u_n, st.w_m, st.w_n,
                                                dts, ne, grid)
        flags[L.FL_CYC_CLIP] += nclip
        if de_c > 0.0:
            acc[L.AC_ATT_CYC] += de_c
            acc[L.AI_CYC] += de_c
        if c == 0 and feed > 0.0:
            acc[L.AI_CYC_FEED] += feed
            acc[L.AI_CYC_UNDER] += under
        # underflow: cyclone dead time, then recycle leg dead time, then back to the bed
        deadtime.step(underflow_line(c), st.u_m, st.u_n, st.r_m, st.r_n, lines, ne, dsc)
        deadtime.step(recycle_line(c), st.r_m, st.r_n, st.u_m, st.u_n, lines, ne, dsc)
        for i in range(ne):
            st.ret_m[i] += st.u_m[i]
            st.ret_n[i] += st.u_n[i]
        # overflow: cyclone dead time, then the next cyclone (or the loss)
        deadtime.step(overflow_line(c), st.w_m, st.w_n, st.o_m, st.o_n, lines, ne, dsc)
    # loss and return
    loss = 0.0
    loss_s = 0.0
    loss_d = 0.0
    circ = 0.0
    for i in range(ne):
        if st.o_m[i] > 0.0 and st.o_n[i] > 0.0:
            d = cbrt_pos(st.o_m[i] / st.o_n[i])
            loss += st.o_m[i]
            loss_s += st.o_m[i] / d
            loss_d += st.o_m[i] * d
        bed_m[i] += st.ret_m[i]
        bed_n[i] += st.ret_n[i]
        circ += st.ret_m[i]
        if loop_qs and st.s_m[i] > 0.0:
            r = st.ret_m[i] / st.s_m[i]
            rfrac[i] = r if r < 0.999999 else 0.999999
    acc[L.AC_LOST] += loss
    acc[L.AI_LOSS] += loss
    acc[L.AI_LOSS_S] += loss_s
    acc[L.AI_LOSS_D] += loss_d
    acc[L.AI_CIRC] += circ


@njit(cache=True)
def subcycled(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, loop_qs, ne, grid, dt, acc, flags):
    """The circulation loop over Δt in sub-cycles of at most one freeboard pass per class (q ≤ 1) when it is
    quasi-steady in the fast scheme, else in one pass (``simulation.loop = "subcycled"``, the scheme before the
    single quasi-steady pass)."""
    ncyc_sub = 1
    if loop_qs and Mb > 0.0:
        nsub = math.ceil(freeboard.max_rate(units.freeboard, ne) * dt / Mb)
        if nsub > L.MAX_SUBCYCLES:  # work bound (a tiny inventory): capped, the entrained fraction is clipped
            nsub = L.MAX_SUBCYCLES
            flags[L.FL_SUBCYCLE_CAP] += 1
        ncyc_sub = max(1, int(nsub))
    dts = dt / ncyc_sub
    dsc = float(ncyc_sub)
    for sub in range(ncyc_sub):
        circulate(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, dts, dsc, loop_qs, ne, grid, acc, flags)


@njit(cache=True)
def single_pass(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, ne, grid, dt, acc, flags):
    """The quasi-steady circulation loop over Δt in one pass (fast scheme; docs/pbm.md "Speed").

    Every hold-up of the loop is quasi-steady (residence times ≪ Δt), so over the step class i meets the
    freeboard q_i = K*_i A Δt / M_bed times per unit mass and returns a fraction r_i per pass. Its bed mass then
    decays exactly as e^(−q_i(1−r_i)) and the step's throughput is E_i = m_i q_i (1 − e^(−λ))/λ, λ = q_i(1 − r_i)
    (:func:`~labreduce.pbm.units.freeboard.entrain`, unclipped). That throughput is sent once through the loop's
    per-pass operators (cyclone attrition per pass and separation at the step's loading, dead times holding
    τ × rate): the q_i passes of a geometric series summed are one pass of the summed feed. The bed is debited
    E_i and credited the return in the same step, so mass is conserved exactly whatever q_i is.

    r_i is the previous step's measured return fraction, which lumps the inflow of debris from coarser classes with
    the class's own return; where it overestimates this step's return a fine class can be pushed below zero. Such
    classes are counted (``FL_ENTR_CLIP``, flagged) and then skipped by entrainment; mass stays exact. This is
    why the single pass is opt-in (``simulation.loop = "single_pass"``, docs/pbm.md "Speed")."""
    m0 = bed_m[:ne].copy()  # the bed masses before the pass
    circulate(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, dt, 1.0, True, ne, grid, acc, flags)
    for i in range(ne):
        if bed_m[i] < 0.0 and m0[i] >= 0.0:
            flags[L.FL_ENTR_CLIP] += 1


@njit(cache=True)
def transport(units, bed_m, bed_n, rfrac, lines, st, dsz, ncyc, ne, grid, dt, acc, flags):
    """Bed and circulation loop for one step Δt [s] (the loop sub-cycled when quasi-steady in the fast scheme)."""
    loop_qs = loop_quasi_steady(units.freeboard.exponential, ncyc, lines)
    m_before = _total(bed_m)
    Mb = step_bed(units.bed, bed_m, bed_n, dsz, grid, dt, acc, flags)  # attrition moves mass between classes only
    tol = L.MB_TOL * units.makeup.m_ref
    m_after = _total(bed_m)
    if flags[L.FL_MB_UNIT] == 0 and not abs(m_after - m_before) <= tol:
        flags[L.FL_MB_UNIT] = 1
        flags[L.FL_MB_STEP] = int(acc[L.AC_STEP]) + 1
    before = m_after + _total(lines.hold) + acc[L.AC_LOST]
    if loop_qs and Mb > 0.0 and units.freeboard.single_pass:
        single_pass(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, ne, grid, dt, acc, flags)
    else:
        subcycled(units, bed_m, bed_n, rfrac, lines, st, ncyc, Mb, loop_qs, ne, grid, dt, acc, flags)
    after = _total(bed_m) + _total(lines.hold) + acc[L.AC_LOST]
    if flags[L.FL_MB_UNIT] == 0 and not abs(after - before) <= tol:
        flags[L.FL_MB_UNIT] = 2
        flags[L.FL_MB_STEP] = int(acc[L.AC_STEP]) + 1


@njit(cache=True)
def _total(a):
    """Σ a (a plain loop: the per-step mass-balance check)."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i]
    return s


@njit(cache=True)
def make_up(units, bed_m, bed_n, mid, acc, flags, makeup_t, makeup_m):
    """Make-up unit after the step (logs time [s] and mass [kg] of each make-up)."""
    added = makeup.step(units.makeup, bed_m, bed_n, mid, acc[L.AC_MAKEUP], acc[L.AC_LOST])
    if added > 0.0 and not (added <= units.makeup.m_ref):  # a deficit above the reference: the ledger broke
        flags[L.FL_MB_UNIT] = 3
        flags[L.FL_MB_STEP] = int(acc[L.AC_STEP])
    if added > 0.0:
        acc[L.AC_MAKEUP] += added
        acc[L.AI_MAKEUP] += added
        k = int(acc[L.AC_NMAKEUP])
        if k < makeup_t.shape[0]:
            makeup_t[k] = acc[L.AC_T]
            makeup_m[k] = added
        acc[L.AC_NMAKEUP] += 1.0
