"""Extents of breakage from sieve masses (thesis Chapter 3, Eqs 3-6 to 3-8 and 3-11).

Shared by every test that separates mother particles from debris on a cut-off sieve: single-particle impact
(SPIT, Scirocco) and cyclone passes. Masses may be in any one unit (the extents are ratios).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Union of the ISO 565 / ISO 3310-1 R20 and R40/3 sieve openings (µm). Counting two sieves down from the lower
# edge of a feed cut reproduces every cut-off of thesis Tables 3-1 and 3-2 (see docs/decisions.md).
DEFAULT_SIEVE_SERIES_UM = (
    20, 25, 32, 36, 38, 40, 45, 50, 53, 56, 63, 71, 75, 80, 90, 100, 106, 112, 125, 140, 150, 160, 180, 200, 212,
    224, 250, 280, 300, 315, 355, 400, 425, 450, 500, 560, 600, 630, 710, 800, 850, 900, 1000, 1120, 1180, 1250,
    1400, 1600, 1700, 1800, 2000, 2240, 2360, 2500, 2800, 3150, 3350, 3550, 4000, 4500, 4750, 5000, 5600,
)


def extent_of_breakage(m_feed, m_mother, m_debris):
    """Extents of breakage R⁻, R⁺, R* and R of a breakage test.

    Parameters
    ----------
    m_feed : array_like
        Feed mass m_f (any mass unit, the same for all three).
    m_mother : array_like
        Mass retained on the cut-off sieve, m_mp.
    m_debris : array_like
        Mass passing the cut-off sieve, m_de.

    Returns
    -------
    dict of ndarray
        ``R_minus`` = m_de / m_f (Eq 3-6, loss attributed to mothers),
        ``R_plus`` = (m_f − m_mp) / m_f (Eq 3-7, loss attributed to debris),
        ``R_star`` = m_de / (m_de + m_mp) (Eq 3-8, collected material only),
        ``R`` = (R⁺ + R⁻)/2 (thesis line 676),
        ``loss`` = m_f − m_mp − m_de (same unit as the masses), ``loss_fraction`` = loss / m_f,
        ``error_band`` = (R⁺ − R⁻)/R⁺ (thesis line 704; NaN where R⁺ = 0).

    Notes
    -----
    With a non-negative loss, R⁻ ≤ R* ≤ R⁺ holds by construction: the unaccounted mass is attributed to neither,
    one or the other side. Inputs are not validated here; readers check signs and the mass balance.

    References
    ----------
    Thesis Chapter 3, Eqs 3-6, 3-7, 3-8.
    """
    mf = np.asarray(m_feed, dtype=float)
    mmp = np.asarray(m_mother, dtype=float)
    mde = np.asarray(m_debris, dtype=float)
    r_minus = mde / mf
    r_plus = (mf - mmp) / mf
    collected = mde + mmp
    with np.errstate(invalid="ignore", divide="ignore"):
        r_star = np.where(collected > 0, mde / np.where(collected > 0, collected, 1.0), np.nan)
        band = np.where(r_plus > 0, (r_plus - r_minus) / np.where(r_plus > 0, r_plus, 1.0), np.nan)
    loss = mf - mmp - mde
    return {"R_minus": r_minus, "R_plus": r_plus, "R_star": r_star, "R": 0.5 * (r_plus + r_minus),
            "loss": loss, "loss_fraction": loss / mf, "error_band": band}


def cutoff_sieve(feed_lo_um: float, series_um=DEFAULT_SIEVE_SERIES_UM, steps: int = 2) -> float:
    """Cut-off sieve opening: ``steps`` sieves below the lower edge of the feed cut in ``series_um`` (µm).

    The thesis rule (Section 3.3; Ahmadian and Ghadiri 2007): "two sieve size cuts below the lower size of the
    feed particles". ``feed_lo_um`` must itself be an opening of the series.
    """
    if not float(steps).is_integer() or steps < 1:  # 0 or fewer steps put the cut-off at or above the feed
        raise ValueError(f"cutoff_steps must be a whole number of sieves >= 1, got {steps!r}")
    s = np.sort(np.asarray(series_um, dtype=float))
    idx = np.where(np.isclose(s, feed_lo_um, rtol=0, atol=1e-9))[0]
    if len(idx) == 0:
        raise ValueError(f"feed lower size {feed_lo_um:g} µm is not an opening of the sieve series")
    j = idx[0] - steps
    if j < 0:
        raise ValueError(f"no sieve {steps} steps below {feed_lo_um:g} µm in the series")
    return float(s[j])


def fragmentation_threshold(d_cutoff, d_feed_lo):
    """Chipping-to-fragmentation threshold R′ = 1 − (d_so/d_f)³ (Eq 3-11).

    ``d_cutoff`` (d_so) and ``d_feed_lo`` (d_f, the lower edge of the feed cut) in the same length unit. Beyond R′
    a mother particle of the feed's lower size would itself pass the cut-off sieve, so the mother/debris split,
    and with it R, is no longer meaningful.
    """
    return 1.0 - (np.asarray(d_cutoff, float) / np.asarray(d_feed_lo, float)) ** 3


def truncate(x, decimals: int = 2):
    """Truncate toward zero to ``decimals`` places (how Tables 3-1/3-2 print R′)."""
    f = 10.0 ** decimals
    return np.trunc(np.asarray(x, float) * f + 1e-9) / f


def representative_size(d_lo, d_hi, method: str = "geometric"):
    """Representative size of a sieve cut: geometric (default; reproduces Table 3-3) or arithmetic mean."""
    d_lo = np.asarray(d_lo, float)
    d_hi = np.asarray(d_hi, float)
    if method == "geometric":
        return np.sqrt(d_lo * d_hi)
    if method == "arithmetic":
        return 0.5 * (d_lo + d_hi)
    if method == "lower":
        return d_lo
    raise ValueError(f"unknown representative size method '{method}' (geometric, arithmetic, lower)")


@dataclass(frozen=True)
class Cut:
    """A feed size cut and its cut-off sieve, sizes in µm."""

    lo_um: float
    hi_um: float
    cutoff_um: float

    @property
    def label(self) -> str:
        return f"{self.lo_um:g}-{self.hi_um:g}"

    @property
    def R_prime(self) -> float:
        return float(fragmentation_threshold(self.cutoff_um, self.lo_um))
