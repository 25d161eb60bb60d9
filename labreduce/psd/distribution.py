"""The discretised particle size distribution: size classes with edges in µm and a fraction per class.

Conventions (ISO 9276-1:1998): the basis r of a distribution is the quantity measured, r = 0 number, 1 length,
2 area, 3 volume (= mass at constant density). ``fractions`` are the class fractions Δ Q_r,i (sum 1, not %);
the cumulative undersize Q_r is given at the class **upper** edges, Q_r(lower edge of the first class) = 0.
The density per unit size is q_r,i = Δ Q_r,i / Δ x_i and per unit ln x is q*_r,i = Δ Q_r,i / Δ ln x_i.

A reader returns a :class:`PSDData` (tidy table + metadata); ``PSDData.distributions()`` gives :class:`PSD`
objects that the statistics functions in :mod:`labreduce.psd.stats` take.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError

BASES = {"q0": 0, "q1": 1, "q2": 2, "q3": 3}
TIDY_COLUMNS = ["size_lo_um", "size_hi_um", "fraction", "basis", "record"]


def basis_order(basis: str | int) -> int:
    """The order r of a basis name ``q0``..``q3`` (or an int 0..3)."""
    if isinstance(basis, (int, np.integer)) and int(basis) in (0, 1, 2, 3):
        return int(basis)
    key = str(basis).strip().lower().replace("Q", "q")
    if key in BASES:
        return BASES[key]
    raise InputError("unknown distribution basis", expected="q0 (number), q1, q2 or q3 (volume/mass)",
                     got=basis, field="basis")


@dataclass
class PSD:
    """One discretised distribution.

    Parameters
    ----------
    edges_um : array (n+1,)
        Class edges in µm, strictly increasing, the first may be 0 (a sieve pan).
    fractions : array (n,)
        Class fractions Δ Q_r (renormalised to sum 1 on construction).
    basis : str
        ``"q0"`` number, ``"q1"``, ``"q2"`` area, ``"q3"`` volume/mass.
    name, record : str, int
        Sample name and record number in its file.
    """

    edges_um: np.ndarray
    fractions: np.ndarray
    basis: str = "q3"
    name: str = ""
    record: int = 1
    meta: dict = field(default_factory=dict)
    _centres: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        e = np.asarray(self.edges_um, dtype=float)
        f = np.asarray(self.fractions, dtype=float)
        where = f"sample '{self.name}' record {self.record}"
        if e.ndim != 1 or f.ndim != 1 or e.size != f.size + 1:
            raise InputError(f"{where}: edges and fractions do not match", expected="n+1 edges for n classes",
                             got=(e.size, f.size))
        if f.size == 0:
            raise InputError(f"{where}: empty distribution", expected="at least one size class")
        if not np.all(np.isfinite(e)) or not np.all(np.isfinite(f)):
            raise InputError(f"{where}: non-numeric size or fraction", expected="finite numbers")
        if np.any(np.diff(e) <= 0) or e[0] < 0:
            raise InputError(f"{where}: size edges are not strictly increasing", expected="increasing edges >= 0",
                             got=e[:5].tolist())
        if np.any(f < -1e-12):
            i = int(np.argmax(f < -1e-12))
            raise InputError(f"{where}: negative fraction in class {e[i]:g}-{e[i + 1]:g} µm",
                             expected="fractions >= 0", got=float(f[i]))
        total = f.sum()
        if not total > 0:
            raise InputError(f"{where}: empty distribution (all fractions zero)", expected="a positive total")
        self.edges_um = e
        self.fractions = np.clip(f, 0.0, None) / total
        self.basis = f"q{basis_order(self.basis)}"

    # ------------------------------------------------------------------ geometry
    @property
    def lo(self) -> np.ndarray:
        return self.edges_um[:-1]

    @property
    def hi(self) -> np.ndarray:
        return self.edges_um[1:]

    @property
    def n_classes(self) -> int:
        return self.fractions.size

    def centres(self, kind: str = "geometric") -> np.ndarray:
        """Representative class sizes in µm.

        ``geometric`` √(lo·hi) (laser-diffraction convention, log-spaced classes), ``arithmetic`` (lo+hi)/2.
        Where a class starts at 0 (sieve pan) the geometric centre is undefined and the arithmetic one is used.
        The result is cached per kind while ``edges_um`` is the same array (the statistics ask for it often).
        """
        hit = self._centres.get(kind)
        if hit is not None and hit[0] is self.edges_um:
            return hit[1].copy()
        c = self._centres_of(kind)
        self._centres[kind] = (self.edges_um, c)
        return c.copy()

    def _centres_of(self, kind: str) -> np.ndarray:
        lo, hi = self.lo, self.hi
        arith = 0.5 * (lo + hi)
        if kind == "arithmetic":
            return arith
        if kind == "geometric":
            with np.errstate(invalid="ignore"):
                g = np.sqrt(lo * hi)
            return np.where(lo > 0, g, arith)
        raise ValueError(f"unknown centre kind {kind!r}")

    def cumulative(self) -> np.ndarray:
        """Cumulative undersize Q_r at the upper edges (last value 1)."""
        return np.cumsum(self.fractions)

    def density(self) -> np.ndarray:
        """q_r per µm."""
        return self.fractions / np.diff(self.edges_um)

    def log_density(self) -> np.ndarray:
        """q*_r per unit ln x (classes starting at 0 use ln(hi/ (hi/2)) i.e. a nominal width ln 2)."""
        lo = np.where(self.lo > 0, self.lo, self.hi / 2.0)
        return self.fractions / np.log(self.hi / lo)

    def to_table(self) -> pd.DataFrame:
        return pd.DataFrame({"size_lo_um": self.lo, "size_hi_um": self.hi, "fraction": self.fractions,
                             "basis": self.basis, "record": self.record})

    def with_fractions(self, fractions, edges_um=None, basis=None) -> "PSD":
        return PSD(self.edges_um if edges_um is None else edges_um, fractions, basis or self.basis, self.name,
                   self.record, dict(self.meta))


@dataclass
class PSDData:
    """What a reader returns.

    ``table`` is tidy: one row per size class per record and basis, columns ``size_lo_um, size_hi_um, fraction,
    basis, record`` (fraction sums to 1 per record and basis). ``meta`` has file-level metadata (``format``,
    ``file``, ``encoding``, ...) and ``meta["records"]``: one dict per record with ``record``, ``name`` and the
    instrument's own metadata and ``reported`` statistics (what the file printed). Files holding statistics only
    (Mastersizer 3000 result table) have an empty table and ``reported`` values.
    """

    table: pd.DataFrame
    meta: dict[str, Any]
    flags: list[Flag] = field(default_factory=list)

    @property
    def records(self) -> list[dict]:
        return self.meta.get("records", [])

    def record_meta(self, record: int) -> dict:
        for r in self.records:
            if r.get("record") == record:
                return r
        return {"record": record}

    def distributions(self, basis: str | None = None) -> list[PSD]:
        """One :class:`PSD` per record (of ``basis``; default: volume q3 if present, else the first basis)."""
        t = self.table
        if t.empty:
            return []
        if basis is None:
            bases = list(dict.fromkeys(t["basis"]))
            basis = "q3" if "q3" in bases else bases[0]
        sel = t[t["basis"] == basis]
        rec = sel["record"].to_numpy()
        lo, hi = sel["size_lo_um"].to_numpy(float), sel["size_hi_um"].to_numpy(float)
        frac = sel["fraction"].to_numpy(float)
        if rec.size == 0:
            return []
        # numpy instead of a pandas groupby + sort per record: 500 records of a Horiba file were seconds
        if rec.size > 1 and (np.any(np.diff(rec) < 0) or np.any((np.diff(rec) == 0) & (np.diff(lo) < 0))):
            order = np.lexsort((lo, rec))
            rec, lo, hi, frac = rec[order], lo[order], hi[order], frac[order]
        metas = {r.get("record"): r for r in reversed(self.records)}
        starts = np.flatnonzero(np.concatenate([[True], rec[1:] != rec[:-1]]))
        out = []
        for a, b in zip(starts, np.append(starts[1:], rec.size)):
            r = int(rec[a])
            edges = edges_from_classes(lo[a:b], hi[a:b], file=self.meta.get("file"))
            m = metas.get(r, {"record": r})
            try:
                out.append(PSD(edges, frac[a:b], basis, str(m.get("name", "")), r, m))
            except InputError as e:  # the PSD knows its record, not its file
                raise e.located(file=self.meta.get("file")) from None
        return out


def edges_from_classes(lo, hi, *, file=None, rtol: float = 1e-6) -> np.ndarray:
    """Turn per-class lower/upper sizes into one edge array; classes must be contiguous."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if lo.size == 0:
        raise InputError("empty distribution", file=file, expected="at least one size class")
    gap = np.abs(hi[:-1] - lo[1:]) > rtol * np.maximum(np.abs(lo[1:]), 1e-12)
    if np.any(gap):
        i = int(np.argmax(gap))
        raise InputError("size classes are not contiguous", file=file,
                         expected=f"class upper edge {hi[i]:g} µm = next lower edge", got=float(lo[i + 1]))
    return np.append(lo, hi[-1])


def tidy_table(edges_um, fractions, basis="q3", record=1) -> pd.DataFrame:
    """Tidy rows for one record (fractions renormalised to 1)."""
    e = np.asarray(edges_um, float)
    f = np.asarray(fractions, float)
    s = f.sum()
    return pd.DataFrame({"size_lo_um": e[:-1], "size_hi_um": e[1:], "fraction": f / s if s > 0 else f,
                         "basis": basis, "record": int(record)})


def tidy_many(records: list[tuple]) -> pd.DataFrame:
    """One tidy table for many ``(edges, fractions, basis, record)`` tuples, built once (the same rows as
    concat_tables of tidy_table; a DataFrame per record and a concat cost more than parsing a large export)."""
    if not records:
        return concat_tables([])
    lo = np.concatenate([np.asarray(e, float)[:-1] for e, *_ in records])
    hi = np.concatenate([np.asarray(e, float)[1:] for e, *_ in records])
    frac = np.concatenate([np.asarray(v, float) / np.sum(v) if np.sum(v) > 0 else np.asarray(v, float)
                           for _, v, *_ in records])
    n = [len(v) for _, v, *_ in records]
    basis = np.repeat(np.array([b for _, _, b, _ in records], dtype=object), n)
    rec = np.repeat(np.array([int(r) for *_, r in records], dtype=np.int64), n)
    return pd.DataFrame({"size_lo_um": lo, "size_hi_um": hi, "fraction": frac, "basis": basis, "record": rec})


def concat_tables(tables: list[pd.DataFrame]) -> pd.DataFrame:
    if not tables:
        return pd.DataFrame({c: pd.Series(dtype=float if c.startswith("size") or c == "fraction" else object)
                             for c in TIDY_COLUMNS})
    return pd.concat(tables, ignore_index=True)[TIDY_COLUMNS]


# ---------------------------------------------------------------------------------------- rebin / truncate

def cumulative_at(psd: PSD, sizes_um, interpolation: str = "linear") -> np.ndarray:
    """Q_r at arbitrary sizes, interpolating the cumulative between class edges.

    ``linear``: linear in size within a class (uniform density per µm, ISO 9276-1 histogram); ``log``: linear in
    ln size (uniform density per ln x; a class starting at 0 is treated linearly).
    """
    x = np.atleast_1d(np.asarray(sizes_um, float))
    e = psd.edges_um
    Q = np.concatenate([[0.0], psd.cumulative()])
    Q[-1] = 1.0
    out = np.empty_like(x)
    for k, xi in enumerate(x):
        if xi <= e[0]:
            out[k] = 0.0
            continue
        if xi >= e[-1]:
            out[k] = 1.0
            continue
        i = int(np.searchsorted(e, xi, side="right") - 1)
        lo, hi = e[i], e[i + 1]
        if interpolation == "log" and lo > 0:
            t = np.log(xi / lo) / np.log(hi / lo)
        elif interpolation in ("linear", "log"):
            t = (xi - lo) / (hi - lo)
        else:
            raise ValueError(f"unknown interpolation {interpolation!r}; use 'linear' or 'log'")
        out[k] = Q[i] + t * (Q[i + 1] - Q[i])
    return out


def rebin(psd: PSD, new_edges_um, interpolation: str = "linear", renormalise: bool = True) -> PSD:
    """Redistribute a PSD onto new class edges, conserving the fraction in every overlap.

    Fractions in a new class are Q(hi) − Q(lo) of the interpolated cumulative (:func:`cumulative_at`). Mass
    outside the new range is dropped; with ``renormalise`` the result sums to 1 again (else the PSD constructor
    still normalises, and the kept fraction is in ``meta['kept_fraction']``).
    """
    ne = np.asarray(new_edges_um, float)
    Q = cumulative_at(psd, ne, interpolation)
    f = np.diff(Q)
    kept = float(f.sum())
    if kept <= 0:
        raise InputError("the new size grid does not overlap the distribution",
                         expected=f"edges within {psd.edges_um[0]:g}-{psd.edges_um[-1]:g} µm",
                         got=[float(ne[0]), float(ne[-1])])
    out = psd.with_fractions(f, edges_um=ne)
    out.meta["kept_fraction"] = kept
    return out


def truncate(psd: PSD, d_max_um: float, interpolation: str = "linear") -> PSD:
    """Truncate at ``d_max_um`` and rescale to unit sum (the thesis's debris-curve rule, Sec. 6.2.7.3:
    "truncating it at d_p,max^de equal to 80 µm and rescaling to have the unitary sum of the mass fractions").

    The class containing d_max is cut at d_max (its fraction interpolated); classes above are dropped.
    """
    e = psd.edges_um
    if d_max_um <= e[0]:
        raise InputError("truncation size below the distribution", expected=f"> {e[0]:g} µm", got=d_max_um)
    if d_max_um >= e[-1]:
        return psd.with_fractions(psd.fractions)
    keep = e[e < d_max_um]
    new_edges = np.append(keep, d_max_um)
    return rebin(psd, new_edges, interpolation)
