"""Loss rates and steady state of the jet rig (thesis §5.3): filter weighings → normalised loss rates (Eqs 5-12,
5-13), the relative difference of successive rates and the 15 % steady-state window (Eq 5-14), the steady rate of a
window, and the percentage-loss indices (Eqs 5-9, 5-10).

Plain SI floats and arrays (s, kg, s⁻¹); pure functions.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

BED_MASS_BASES = ("measurement", "interval_start", "initial")
STEADY_VALUES = ("window_mean", "last", "median")


def relative_difference_percent(r_prev, r_next):
    """Relative percentage difference of two successive rates, thesis Eq 5-14.

    e = |Ṙ(t+Δt) − Ṙ(t)| / mean(Ṙ(t+Δt), Ṙ(t)) × 100  [%]   (arithmetic mean, as printed)

    A pair whose mean is not positive (noise-dominated, or a filter losing mass) has no relative difference: NaN,
    which never counts as steady.
    """
    a = np.asarray(r_prev, float)
    b = np.asarray(r_next, float)
    m = 0.5 * (a + b)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(m > 0, np.abs(b - a) / np.where(m > 0, m, 1.0) * 100.0, np.nan)


def loss_rates(t_s, filter_kg, replaced, m_bed0_kg: float, basis: str = "measurement") -> pd.DataFrame:
    """Normalised loss rate per weighing interval, thesis Eqs 5-12 and 5-13.

    Ṙ_FB,k = Δm_filter,k / (m_bed,k Δt_k)   (5-12),   m_bed = m_bed,0 − Σ Δm_filter   (5-13)

    Parameters
    ----------
    t_s : array_like
        Weighing times [s] (increasing).
    filter_kg : array_like
        Filter mass at each weighing [kg].
    replaced : array_like of bool
        True where the filter was replaced at that time: that row's mass is the new filter's tare, the interval
        ending there has no measured gain (no rate), and the cumulative loss carries over.
    m_bed0_kg : float
        Initial bed mass [kg].
    basis : {"measurement", "interval_start", "initial"}
        Bed mass used in Eq 5-12: at the weighing that closes the interval (Eq 5-13 summed up to and including
        Δm_k, the reading of "at the time of measurement"), at the start of the interval, or m_bed,0 throughout.

    Returns
    -------
    DataFrame
        One row per interval k = 1..n−1: ``i_end`` (row position of the closing weighing), ``t_start_s``,
        ``t_end_s``, ``dt_s``, ``dm_kg``, ``cum_loss_kg``, ``bed_mass_kg``, ``rate_per_s`` (NaN where not
        measured), ``measured``.
    """
    if basis not in BED_MASS_BASES:
        raise ValueError(f"bed_mass_basis must be one of {BED_MASS_BASES}")
    t = np.asarray(t_s, float)
    m = np.asarray(filter_kg, float)
    rep = np.asarray(replaced, bool)
    rows = []
    cum = 0.0
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        measured = not rep[k]
        dm = m[k] - m[k - 1] if measured else 0.0
        before = cum
        cum += dm
        mb = {"measurement": m_bed0_kg - cum, "interval_start": m_bed0_kg - before, "initial": m_bed0_kg}[basis]
        rate = dm / (mb * dt) if measured else np.nan
        rows.append({"i_end": k, "t_start_s": t[k - 1], "t_end_s": t[k], "dt_s": dt, "dm_kg": dm,
                     "cum_loss_kg": cum, "bed_mass_kg": mb, "rate_per_s": rate, "measured": measured})
    return pd.DataFrame(rows, columns=["i_end", "t_start_s", "t_end_s", "dt_s", "dm_kg", "cum_loss_kg",
                                       "bed_mass_kg", "rate_per_s", "measured"])


@dataclass
class SteadyWindow:
    """Result of :func:`steady_state_window` for one condition segment.

    ``start`` is the position (in the segment's measured rates) of the first rate of the first run of ``count``
    consecutive e values below the threshold; None when the segment never becomes steady.
    """

    steady: bool
    start: int | None
    e_percent: np.ndarray  # e[j] compares rates j-1 and j (e[0] is NaN)
    threshold: float
    count: int
    reason: str = ""


def _drift(t_s, r) -> tuple[float, float]:
    """Linear drift of rates across a window: (total change / mean, t statistic of the slope)."""
    t = (np.asarray(t_s, float) - t_s[0]) / 86400.0
    r = np.asarray(r, float)
    if len(r) < 4 or np.ptp(t) == 0:
        return 0.0, 0.0
    A = np.column_stack([np.ones_like(t), t])
    coef, res, *_ = np.linalg.lstsq(A, r, rcond=None)
    resid = r - A @ coef
    s2 = float(resid @ resid) / (len(r) - 2)
    se = np.sqrt(s2 / float(((t - t.mean()) ** 2).sum())) if s2 > 0 else 0.0
    tstat = coef[1] / se if se > 0 else np.inf
    return float(coef[1] * t[-1] / r.mean()), float(tstat)


def steady_state_window(rates, threshold_percent: float = 15.0, count: int = 2, t_s=None,
                        drift_limit_percent: float | None = None, from_run_start: bool = False) -> SteadyWindow:
    """Steady state by the thesis criterion (§5.3, Eq 5-14).

    "When [e] is less than 15 %, for at least two consecutive values, steady state is assumed to be reached, and the
    loss rate is considered as attrition." The rule is read as ``count`` consecutive e values (``count + 1``
    consecutive rates). Steady state is *reached* at the rate that completes the run (the criterion is confirmed
    there) and holds from that rate to the end of the segment; with ``from_run_start`` the window also takes the
    earlier rates of the run (which may still carry up to ~15 % of a decaying transient).

    The criterion compares neighbours only, so a slow decay (a few % per interval) passes it early. With
    ``drift_limit_percent`` (and ``t_s``), a start is accepted only if the rates from it to the end of the segment do
    not drift by more than that percentage of their mean (linear fit, slope significant at |t| > 2); otherwise the
    next qualifying run is tried. If none passes, the first qualifying run is kept and ``reason`` says it drifts.

    Parameters
    ----------
    rates : array_like
        The segment's measured rates in time order [s⁻¹].
    threshold_percent : float
        Threshold on e [%] (thesis: 15).
    count : int
        Consecutive e values required (thesis: 2). ``count = 1`` is the other reading (two rates, one e).
    t_s : array_like, optional
        Interval end times [s] (needed for the drift check).
    drift_limit_percent : float, optional
        Largest drift accepted across the steady window (None: thesis criterion only).
    from_run_start : bool
        Start the window at the first rate of the qualifying run instead of the rate that completes it.

    Returns
    -------
    SteadyWindow
    """
    r = np.asarray(rates, float)
    count = int(count)
    if count < 1:
        raise ValueError("count must be at least 1")
    e = np.full(len(r), np.nan)
    if len(r) >= 2:
        e[1:] = relative_difference_percent(r[:-1], r[1:])
    if len(r) < count + 1:
        return SteadyWindow(False, None, e, threshold_percent, count,
                            f"too short: {len(r)} rate(s), the criterion needs {count + 1}")
    starts = []
    run = 0
    for j in range(1, len(r)):
        run = run + 1 if e[j] < threshold_percent else 0
        if run >= count:
            starts.append(j - count if from_run_start else j)
    if not starts:
        return SteadyWindow(False, None, e, threshold_percent, count,
                            f"no {count} consecutive relative differences below {threshold_percent:g} %")
    if drift_limit_percent is None or t_s is None:
        return SteadyWindow(True, starts[0], e, threshold_percent, count)
    t = np.asarray(t_s, float)
    for j in starts:
        d, ts = _drift(t[j:], r[j:])
        if abs(d) * 100 <= drift_limit_percent or abs(ts) < 2.0:
            return SteadyWindow(True, j, e, threshold_percent, count)
    d, _ = _drift(t[starts[0]:], r[starts[0]:])
    return SteadyWindow(True, starts[0], e, threshold_percent, count,
                        f"every qualifying window drifts (by {100 * d:.0f} % from the first)")


def window_rate(dm_kg, bed_mass_kg, dt_s, how: str = "window_mean") -> tuple[float, float, int]:
    """The steady rate of a window and its standard error.

    ``window_mean`` is the time-weighted mean Σ Δm / Σ (m_bed Δt) (equal to the mean rate for equal intervals);
    ``median`` and ``last`` are as named. The standard error is the sample standard deviation of the window's
    rates over √n (conservative for pure weighing noise, whose errors cancel between consecutive intervals).

    Returns
    -------
    (rate, se, n) : float, float, int
    """
    dm = np.asarray(dm_kg, float)
    mb = np.asarray(bed_mass_kg, float)
    dt = np.asarray(dt_s, float)
    r = dm / (mb * dt)
    n = len(r)
    if n == 0:
        return float("nan"), float("nan"), 0
    if how == "window_mean":
        val = float(dm.sum() / (mb * dt).sum())
    elif how == "median":
        val = float(np.median(r))
    elif how == "last":
        val = float(r[-1])
    else:
        raise ValueError(f"steady_value must be one of {STEADY_VALUES}")
    se = float(np.std(r, ddof=1) / np.sqrt(n)) if n >= 2 else float("nan")
    return val, se, n


def window_drift(wg: pd.DataFrame, val: float) -> float:
    """Linear drift across a steady window (columns ``t_end_s``, ``rate_per_s``) as a fraction of its steady rate
    ``val``: slope of a straight line through the rates [s⁻¹ day⁻¹] × window length [day] / val. The criterion of
    Eq 5-14 compares neighbours only and can pass a slow decay; this measures it."""
    tt = (wg["t_end_s"].to_numpy() - wg["t_end_s"].iloc[0]) / 86400
    sl = np.polyfit(tt, wg["rate_per_s"].to_numpy(), 1)[0]
    return sl * tt[-1] / val if val else 0.0


def percent_loss_per_hour(rate_per_s):
    """Percentage loss per hour, thesis Eq 5-10 (Cabello et al. 2016): A = Ṙ · 3600 · 100 [% h⁻¹]."""
    return np.asarray(rate_per_s, float) * 3600.0 * 100.0


def air_jet_index_5h(rate_per_s):
    """ASTM D5757-style air-jet index from a steady rate: % of the bed lost in 5 h, 100 (1 − exp(−5 h · Ṙ)).

    Eq 5-9 (AJI = 100 m_fines,5h / m_solids) measured in the ASTM apparatus (3 × 0.381 mm orifices) from a fresh
    load; here it is the steady-state equivalent of this rig's rate, not the standard test.
    """
    return 100.0 * (1.0 - np.exp(-np.asarray(rate_per_s, float) * 5 * 3600.0))


