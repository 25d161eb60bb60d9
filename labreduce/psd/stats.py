"""Statistics of a discretised PSD, following ISO 9276-1:1998 and ISO 9276-2:2014.

Conventions stated once here (every function's docstring repeats what it uses):

* Cumulative undersize Q_r is known at the class upper edges; between edges it is interpolated, either
  ``"linear"`` in size (uniform q_r per µm inside a class, the ISO 9276-1 histogram; reproduces Beckman LS 230
  d10/d50/d90 and CAMSIZER/GS-Package x(Q3) values) or ``"log"`` (linear in ln x, uniform q*_r per ln x;
  Malvern's own interpolation is neither; ``"pchip"`` (monotone cubic through Q_r against ln x) matches
  Mastersizer 2000 d10/d50/d90 within 0.7 %).
* Representative class size for moments (``centre``): ``"geometric"`` √(x_lo x_hi) (Malvern, Beckman; the
  default), ``"arithmetic"`` (x_lo+x_hi)/2, or ``"e799"``: the class mean of x^k for uniform density in x,
  (x_hi^(k+1) − x_lo^(k+1)) / ((k+1)(x_hi − x_lo)) (ASTM E799, as in ``fluids``). A class starting at 0 (sieve
  pan) always uses the arithmetic centre for ``"geometric"``.
* Moment-ratio means (ISO 9276-2 Eq. 7): D[p,q] = (Σ n_i x_i^p / Σ n_i x_i^q)^(1/(p−q)) with number fractions
  n_i ∝ ΔQ_r,i / x_i^r; D[p,p] = exp(Σ n x^p ln x / Σ n x^p). D[4,3] = Σ ΔQ3 x, D[3,2] = 1/Σ(ΔQ3/x) (Sauter).
"""
from __future__ import annotations

import functools

import math
from dataclasses import dataclass

import numpy as np

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSD, basis_order

INTERPOLATIONS = ("linear", "log", "pchip")
CENTRES = ("geometric", "arithmetic", "e799")


# ------------------------------------------------------------------------------------------- percentiles

def percentile(psd: PSD, percent: float, interpolation: str = "linear") -> float:
    """Size x (µm) at which the cumulative undersize Q_r reaches ``percent`` % (ISO 9276-1, x_{r,p}).

    Parameters
    ----------
    psd : PSD
    percent : float
        0..100 (d10 → 10).
    interpolation : {"linear", "log", "pchip"}
        Between the class edges bracketing the value: ``linear`` in size; ``log``, linear in ln size; ``pchip``,
        a monotone cubic (PCHIP) through Q_r(ln x) at all edges. A class starting at 0 is interpolated linearly.
        Beckman LS and CAMSIZER (GS-Package) percentiles are ``linear``; Malvern Mastersizer 2000 percentiles
        (method undocumented) are matched within 0.7 % by ``pchip``, within 2 % by ``linear``/``log``.

    Returns
    -------
    float
        Size in µm, in the basis of ``psd`` (q3 → dv).
    """
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"unknown interpolation {interpolation!r}; use one of {INTERPOLATIONS}")
    if not 0.0 <= percent <= 100.0:
        raise ValueError("percent must be within 0..100")
    target = percent / 100.0
    e = psd.edges_um
    Q = np.concatenate([[0.0], psd.cumulative()])
    Q[-1] = 1.0
    if target <= 0.0:
        return float(e[np.argmax(Q > 0) - 1]) if np.any(Q > 0) else float(e[0])
    # first upper edge where Q >= target; the class i spans e[i-1]..e[i]
    i = int(np.searchsorted(Q, target - 1e-15, side="left"))
    i = min(max(i, 1), len(e) - 1)
    q0, q1 = Q[i - 1], Q[i]
    lo, hi = e[i - 1], e[i]
    t = 0.0 if q1 <= q0 else (target - q0) / (q1 - q0)
    if interpolation == "pchip" and lo > 0 and q1 > q0:
        f = _pchip_log_cumulative(psd)
        a, b = q0 - target, q1 - target  # the interpolant passes through the knots
        if b <= 0.0:  # the interpolant reaches the target only at the upper edge (round-off at Q = 1)
            return float(hi)
        if a >= 0.0:
            return float(lo)
        return float(np.exp(_pchip_root(f, np.log(lo), np.log(hi), target)))
    if interpolation in ("log", "pchip") and lo > 0:
        return float(lo * (hi / lo) ** t)
    return float(lo + t * (hi - lo))


def _pchip_log_cumulative(psd: PSD):
    """Monotone cubic (PCHIP, Fritsch & Carlson 1980) interpolant of Q_r against ln x through the class edges
    (edges > 0 only). Cached per distribution (edges and fractions), since a summary asks for ~14 percentiles."""
    e = np.ascontiguousarray(psd.edges_um, float)
    f = np.ascontiguousarray(psd.fractions, float)
    return _pchip_cached(e.tobytes(), f.tobytes())


@functools.lru_cache(maxsize=64)
def _pchip_cached(edges: bytes, fractions: bytes):
    from scipy.interpolate import PchipInterpolator  # heavy: loaded on first use

    e = np.frombuffer(edges, float)
    Q = np.concatenate([[0.0], np.cumsum(np.frombuffer(fractions, float))])
    Q[-1] = 1.0
    pos = e > 0
    return PchipInterpolator(np.log(e[pos]), Q[pos])


def _pchip_root(f, u0: float, u1: float, target: float) -> float:
    """The u in [u0, u1] (one knot interval of ``f``) where the PCHIP cubic equals ``target``.

    The interval's cubic c₀t³ + c₁t² + c₂t + c₃ (t = u − u0) is monotone there, so Newton steps safeguarded by
    bisection converge to its unique root; plain floats, because ~14 percentiles per summary made the numpy
    overhead of a general root finder the cost of ``psd stats``.
    """
    j = int(np.clip(np.searchsorted(f.x, u0, side="right") - 1, 0, len(f.x) - 2))
    if abs(float(f.x[j]) - u0) > 1e-12 or abs(float(f.x[j + 1]) - u1) > 1e-9 * max(1.0, abs(u1)):
        from scipy.optimize import brentq  # not one knot interval (edges are the knots, so not expected)

        return brentq(lambda u: float(f(u)) - target, u0, u1, xtol=1e-13, rtol=1e-13)
    c0, c1, c2, c3 = (float(v) for v in f.c[:, j])
    c3 -= target
    lo, hi, t = 0.0, u1 - u0, 0.5 * (u1 - u0)
    for _ in range(100):
        g = ((c0 * t + c1) * t + c2) * t + c3
        if g > 0.0:
            hi = t
        else:
            lo = t
        dg = (3.0 * c0 * t + 2.0 * c1) * t + c2
        tn = t - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not lo < tn < hi:
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-14 * max(1.0, abs(u1)):
            return u0 + tn
        t = tn
    return u0 + t


def percentiles(psd: PSD, percents=(10, 50, 90), interpolation: str = "linear") -> dict[float, float]:
    """:func:`percentile` for several values, as ``{percent: size_um}``."""
    return {p: percentile(psd, p, interpolation) for p in percents}


# ------------------------------------------------------------------------------- representative sizes

def class_power(psd: PSD, k: float, centre: str = "geometric") -> np.ndarray:
    """Representative x_i^k of every class (µm^k) for the chosen ``centre`` convention (module docstring)."""
    if centre == "e799":
        lo, hi = psd.lo, psd.hi
        if abs(k + 1) < 1e-12:
            return np.log(hi / np.where(lo > 0, lo, np.nan)) / (hi - lo)
        return (hi ** (k + 1) - lo ** (k + 1)) / ((k + 1) * (hi - lo))
    if centre not in CENTRES:
        raise ValueError(f"unknown centre {centre!r}; use one of {CENTRES}")
    return psd.centres(centre) ** k


def number_fractions(psd: PSD, centre: str = "geometric") -> np.ndarray:
    """Number fractions n_i ∝ ΔQ_r,i / x_i^r (ISO 9276-2 Eq. 4), summing to 1."""
    r = basis_order(psd.basis)
    n = psd.fractions / class_power(psd, r, centre)
    return n / n.sum()


def convert_basis(psd: PSD, to: str | int, centre: str = "geometric") -> PSD:
    """Convert between bases (number q0, length q1, area q2, volume q3): ΔQ_s,i ∝ ΔQ_r,i x_i^(s−r).

    ISO 9276-1 Eq. 3 / ISO 9276-2 Eq. 4, with x_i the representative class size of ``centre``; with
    ``"e799"`` the class means of x^s and x^r are used (as ``fluids`` does).
    """
    s = basis_order(to)
    w = number_fractions(psd, centre) * class_power(psd, s, centre)
    return psd.with_fractions(w, basis=f"q{s}")


def moment_mean(psd: PSD, p: float, q: float, centre: str = "geometric") -> float:
    """Moment-ratio mean diameter D[p,q] in µm (ISO 9276-2:2014 Eq. 7; Alderliesten 1990).

    D[p,q] = (Σ n_i x_i^p / Σ n_i x_i^q)^(1/(p−q)); for p = q, D[p,p] = exp(Σ n_i x_i^p ln x_i / Σ n_i x_i^p).
    n_i are the number fractions (:func:`number_fractions`). D[1,0] number-length mean, D[3,2] Sauter mean,
    D[4,3] De Brouckere (volume-weighted) mean.
    """
    n = number_fractions(psd, centre)
    if p == q:
        w = n * class_power(psd, p, centre)
        return float(np.exp(np.sum(w * np.log(class_power(psd, 1, centre))) / np.sum(w)))
    num = np.sum(n * class_power(psd, p, centre))
    den = np.sum(n * class_power(psd, q, centre))
    return float((num / den) ** (1.0 / (p - q)))


def d43(psd: PSD, centre: str = "geometric") -> float:
    """D[4,3] volume-weighted mean (µm), ISO 9276-2."""
    return moment_mean(psd, 4, 3, centre)


def d32(psd: PSD, centre: str = "geometric") -> float:
    """D[3,2] Sauter mean (µm), ISO 9276-2; for a volume basis 1/Σ(ΔQ3,i/x_i)."""
    return moment_mean(psd, 3, 2, centre)


def d10_mean(psd: PSD, centre: str = "geometric") -> float:
    """D[1,0] number-length mean (µm), ISO 9276-2."""
    return moment_mean(psd, 1, 0, centre)


# ------------------------------------------------------------------------------------------ moments

@dataclass
class Moments:
    """Weighted moments of size in the PSD's own basis (arithmetic, µm) or of φ / ln x (geometric)."""

    mean: float
    sd: float
    variance: float
    skewness: float
    kurtosis: float  # excess kurtosis (normal = 0)

    def to_dict(self) -> dict:
        return dict(mean=self.mean, sd=self.sd, variance=self.variance, skewness=self.skewness,
                    kurtosis=self.kurtosis)


def _weighted_moments(x, w) -> Moments:
    w = np.asarray(w, float) / np.sum(w)
    m = float(np.sum(w * x))
    var = float(np.sum(w * (x - m) ** 2))
    sd = math.sqrt(var)
    skew = float(np.sum(w * (x - m) ** 3) / sd ** 3) if sd > 0 else float("nan")
    kurt = float(np.sum(w * (x - m) ** 4) / var ** 2 - 3.0) if var > 0 else float("nan")
    return Moments(m, sd, var, skew, kurt)


def arithmetic_moments(psd: PSD, centre: str = "geometric") -> Moments:
    """Arithmetic (method-of-moments) statistics of size in the PSD's own basis.

    mean = Σ w_i x_i, variance = Σ w_i (x_i − mean)², skewness = m3/sd³, kurtosis = m4/var² − 3 (excess), with
    w_i = ΔQ_r,i and x_i the class centre. This is the Beckman Coulter LS "Statistics" convention (Mean, S.D.,
    Variance, Skewness, Kurtosis of the volume distribution; the LS 230 values are reproduced to 1e-5).
    """
    return _weighted_moments(psd.centres(centre if centre != "e799" else "arithmetic"), psd.fractions)


def phi(size_um) -> np.ndarray:
    """Krumbein φ = −log2(x / 1 mm)."""
    return -np.log2(np.asarray(size_um, float) / 1000.0)


def size_from_phi(p) -> np.ndarray:
    return 1000.0 * 2.0 ** (-np.asarray(p, float))


def log_moments(psd: PSD) -> Moments:
    """Method-of-moments statistics in φ units (McManus 1988 / Krumbein), class centre φ at the geometric
    class-centre size; mean in φ (size = 2^−mean mm), sd = sorting in φ."""
    return _weighted_moments(phi(psd.centres("geometric")), psd.fractions)


# ---------------------------------------------------------------------------------- shape statistics

def span(psd: PSD, interpolation: str = "linear") -> float:
    """Span = (x90 − x10) / x50 (Malvern convention)."""
    d = percentiles(psd, (10, 50, 90), interpolation)
    return (d[90] - d[10]) / d[50]


def uniformity(psd: PSD, interpolation: str = "linear", centre: str = "geometric") -> float:
    """Malvern uniformity U = Σ ΔQ_i |x50 − x_i| / (x50 Σ ΔQ_i) (Mastersizer 2000 manual, 'Uniformity')."""
    x50 = percentile(psd, 50, interpolation)
    return float(np.sum(psd.fractions * np.abs(x50 - psd.centres(centre if centre != "e799" else "geometric")))
                 / x50)


def coefficient_of_uniformity(psd: PSD, interpolation: str = "log") -> tuple[float, float]:
    """Geotechnical Cu = D60/D10 and Cc = D30² / (D60 D10) (ASTM D2487)."""
    d = percentiles(psd, (10, 30, 60), interpolation)
    return d[60] / d[10], d[30] ** 2 / (d[60] * d[10])


#: A mode must rise above the lower of its two saddles (the lowest points between it and the nearest higher peak,
#: or the range end, on each side: its topographic prominence) by this share of the highest peak.
MODE_PROMINENCE = 0.10
#: Before peaks are picked the log-density is smoothed by a Gaussian in ln x whose σ is this share of the ln-size
#: range (counting noise of a Coulter counter's 256-400 bins makes dozens of 1-bin "peaks" otherwise).
MODE_SMOOTHING = 0.01


def _smoothed(y: np.ndarray, x: np.ndarray, w: np.ndarray, share: float) -> np.ndarray:
    """``y`` smoothed by a Gaussian of σ = share × (x range), weighted by the class widths ``w`` (in ln x)."""
    span = float(x[-1] - x[0])
    if share <= 0 or span <= 0 or y.size < 3:
        return y
    sigma = share * span
    k = np.exp(-0.5 * ((x[:, None] - x[None, :]) / sigma) ** 2) * w[None, :]
    return (k @ y) / k.sum(axis=1)


def _prominent_peaks(y: np.ndarray, min_prominence: float) -> list[tuple[int, int, int]]:
    """(peak, first, last index of its slopes) of the local maxima of ``y`` whose prominence is at least
    ``min_prominence`` × max(y); the density is taken as 0 beyond both ends of the range."""
    yp = np.concatenate([[0.0], y, [0.0]])
    n, top = yp.size, float(np.max(y))
    mid = yp[1:-1]
    cand = np.flatnonzero((mid > 0) & (mid >= yp[:-2]) & (mid > yp[2:])) + 1
    out = []
    for i in cand:
        higher_left = np.flatnonzero(yp[:i] > yp[i])
        higher_right = np.flatnonzero(yp[i + 1:] > yp[i])
        j = higher_left[-1] if higher_left.size else 0
        k = i + 1 + higher_right[0] if higher_right.size else n - 1
        saddle = max(float(np.min(yp[j:i])), float(np.min(yp[i + 1:k + 1])))
        if yp[i] - saddle < min_prominence * top:
            continue
        lo, hi = i, i  # the peak's own slopes: down to the nearest local minimum on each side
        while lo > 1 and yp[lo - 1] <= yp[lo]:
            lo -= 1
        while hi < n - 2 and yp[hi + 1] <= yp[hi]:
            hi += 1
        out.append((int(i) - 1, lo - 1, hi - 1))
    return out


def modes(psd: PSD, min_relative_height: float = 0.05, refine: bool = False,
          min_prominence: float = MODE_PROMINENCE, smoothing: float = MODE_SMOOTHING) -> list[float]:
    """Mode sizes (µm), highest first: the prominent maxima of the log-density q*_r = ΔQ / Δ ln x.

    Peaks are picked on the log-density smoothed in ln x (σ = ``smoothing`` × the ln-size range,
    :data:`MODE_SMOOTHING`) and kept when their topographic prominence is at least ``min_prominence`` × the
    highest peak (:data:`MODE_PROMINENCE`) and their height at least ``min_relative_height`` × the highest.
    Each kept peak is reported at the class of the unsmoothed maximum on its slopes: by default the
    geometric centre of that class (the Beckman LS convention: the LS 230 "Mode" 50.2242 µm is exactly that);
    with ``refine`` the maximum is interpolated by a parabola through the three log-density points in ln x (a
    maximum at a range end stays the class centre). ``min_prominence=0, smoothing=0`` gives every local maximum.
    """
    y = psd.log_density()
    x = np.log(psd.centres("geometric"))
    n = y.size
    if n == 1:
        return [float(np.exp(x[0]))]
    yp = np.concatenate([[0.0], y, [0.0]])
    raw_peaks = int(np.count_nonzero((yp[1:-1] > 0) & (yp[1:-1] >= yp[:-2]) & (yp[1:-1] > yp[2:])))
    lo = np.where(psd.lo > 0, psd.lo, psd.hi / 2.0)
    # one local maximum: smoothing cannot add a peak and it is its own saddle-free mode (the common case, fast)
    ys = y if raw_peaks <= 1 else _smoothed(y, x, np.log(psd.hi / lo), smoothing)
    peaks = []
    for c, lb, rb in _prominent_peaks(ys, min_prominence):
        # the unsmoothed maximum on the peak's slopes (the peak itself when it is that maximum, as on a plateau)
        i = c if y[c] >= np.max(y[lb:rb + 1]) else lb + int(np.argmax(y[lb:rb + 1]))
        if y[i] > 0 and i not in peaks:
            peaks.append(i)
    top = max((y[i] for i in peaks), default=0.0)
    out = []
    for i in sorted(peaks, key=lambda i: -y[i]):
        if y[i] < min_relative_height * top:
            continue
        xm = x[i]
        if refine and 0 < i < n - 1:
            x0, x1, x2 = x[i - 1], x[i], x[i + 1]
            y0, y1, y2 = y[i - 1], y[i], y[i + 1]
            den = (x0 - x1) * (x0 - x2) * (x1 - x2)
            a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
            b = (x2 ** 2 * (y0 - y1) + x1 ** 2 * (y2 - y0) + x0 ** 2 * (y1 - y2)) / den
            if a < 0:
                xm = float(np.clip(-b / (2 * a), x0, x2))
        out.append(float(np.exp(xm)))
    return out


def specific_surface_area(psd: PSD, density_kg_m3: float | None = None, centre: str = "geometric") -> float:
    """Specific surface area of spheres, 6 / D[3,2] (ISO 9276-2 Eq. 19).

    Returns m²/m³ (volume-specific, VSSA) when ``density_kg_m3`` is None, else m²/kg (mass-specific,
    6 / (ρ D[3,2])). Malvern prints m²/g assuming 1 g/cm³ unless a density is set: m²/g = value(m²/kg)/1000.
    """
    x32_m = d32(psd, centre) * 1e-6
    vssa = 6.0 / x32_m
    return vssa if density_kg_m3 is None else vssa / float(density_kg_m3)


@dataclass
class FolkWard:
    """Folk & Ward (1957) graphic statistics in φ units; ``mean_um`` = 2^−Mz mm."""

    mean_phi: float
    sorting_phi: float
    skewness: float
    kurtosis: float

    @property
    def mean_um(self) -> float:
        return float(size_from_phi(self.mean_phi))

    def to_dict(self) -> dict:
        return dict(mean_phi=self.mean_phi, mean_um=self.mean_um, sorting_phi=self.sorting_phi,
                    skewness=self.skewness, kurtosis=self.kurtosis)


def folk_ward(psd: PSD, interpolation: str = "linear") -> FolkWard:
    """Folk & Ward (1957) graphic mean, sorting, skewness and kurtosis.

    φ_n is the φ value at which n % of the sample is **coarser** (i.e. (100−n) % finer by the cumulative
    undersize). Mz = (φ16+φ50+φ84)/3; σ_I = (φ84−φ16)/4 + (φ95−φ5)/6.6;
    Sk_I = (φ16+φ84−2φ50)/(2(φ84−φ16)) + (φ5+φ95−2φ50)/(2(φ95−φ5)); K_G = (φ95−φ5)/(2.44(φ75−φ25)).
    The sizes come from :func:`percentile` with ``interpolation`` (linear in µm reproduces GS-Package).
    """
    ph = {n: float(phi(percentile(psd, 100 - n, interpolation))) for n in (5, 16, 25, 50, 75, 84, 95)}
    mz = (ph[16] + ph[50] + ph[84]) / 3.0
    sd = (ph[84] - ph[16]) / 4.0 + (ph[95] - ph[5]) / 6.6
    sk = ((ph[16] + ph[84] - 2 * ph[50]) / (2 * (ph[84] - ph[16]))
          + (ph[5] + ph[95] - 2 * ph[50]) / (2 * (ph[95] - ph[5])))
    kg = (ph[95] - ph[5]) / (2.44 * (ph[75] - ph[25]))
    return FolkWard(mz, sd, sk, kg)


# ------------------------------------------------------------------------------------------ summary

def summary(psd: PSD, interpolation: str = "linear", centre: str = "geometric") -> dict:
    """All the usual statistics of one PSD as a flat dict (sizes in µm).

    Keys: ``d10_um, d50_um, d90_um`` (in the PSD's basis; for q3 these are Dv10..), ``d10_mean_um`` (D[1,0]),
    ``d32_um, d43_um, span, uniformity, modes_um, vssa_m2_m3``, arithmetic ``mean_um, sd_um, skewness,
    kurtosis`` and Folk & Ward ``fw_*``. Values that cannot be formed (e.g. Folk & Ward on a distribution whose
    tails are a single class) are NaN.
    """
    d = percentiles(psd, (10, 50, 90), interpolation)
    am = arithmetic_moments(psd, centre)
    out = {
        "basis": psd.basis, "n_classes": psd.n_classes, "interpolation": interpolation, "centre": centre,
        "size_min_um": float(psd.edges_um[0]), "size_max_um": float(psd.edges_um[-1]),
        "d10_um": d[10], "d50_um": d[50], "d90_um": d[90],
        "d10_mean_um": moment_mean(psd, 1, 0, centre),
        "d32_um": moment_mean(psd, 3, 2, centre), "d43_um": moment_mean(psd, 4, 3, centre),
        "span": (d[90] - d[10]) / d[50], "uniformity": uniformity(psd, interpolation, centre),
        "modes_um": modes(psd),
        "vssa_m2_m3": specific_surface_area(psd, None, centre),
        "mean_um": am.mean, "sd_um": am.sd, "skewness": am.skewness, "kurtosis": am.kurtosis,
    }
    try:
        fw = folk_ward(psd, interpolation)
        out.update({f"fw_{k}": v for k, v in fw.to_dict().items()})
    except (ZeroDivisionError, FloatingPointError, ValueError):
        out.update({f"fw_{k}": float("nan") for k in ("mean_phi", "mean_um", "sorting_phi", "skewness",
                                                      "kurtosis")})
    return out


def require_distribution(data, file=None) -> list[PSD]:
    """Distributions of a reader result, or an InputError when the file carries statistics only."""
    ds = data.distributions()
    if not ds:
        raise InputError("file has no size distribution (statistics only)", file=file or data.meta.get("file"),
                         expected="size classes with fractions")
    return ds
