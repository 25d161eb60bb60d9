"""Per-record statistics of a read PSD file: the ``samples`` of ``labreduce psd stats --json`` and of the psd kind.

:func:`record_stats` takes what a reader returned (:class:`~labreduce.psd.distribution.PSDData`: records,
distributions, format, flags) and gives one dict per record: volume-basis percentiles Dv10/Dv50/Dv90 by the
instrument family's own interpolation (``data.meta["percentiles"]``, stamped by the reader registry), the moment means D[3,2],
D[4,3] (ISO 9276-2 Eq. 7), span, modes, Folk & Ward, and the statistics the file itself reports.
"""
from __future__ import annotations

import math

from labreduce.psd import stats as S
from labreduce.psd.distribution import PSD

STATISTICS_ONLY = {"basis": None, "interpolation": None, "dv10_um": None, "dv50_um": None, "dv90_um": None,
                   "d32_um": None, "d43_um": None, "span": None}

#: Basis code -> name. A reader may name its records' basis itself (``rec["basis_name"]``: sieve masses are
#: ``mass``, held as q3, the same distribution as volume at one density).
BASIS_NAMES = {"q0": "number", "q1": "length", "q2": "area", "q3": "volume"}
#: Basis a user may ask for (``psd stats --basis``) -> code; the percentile keys' prefix (dv10_um, dn10_um).
BASIS_CODES = {"volume": "q3", "number": "q0", "mass": "q3"}
_PREFIX = {"q3": "dv", "q0": "dn"}


def volume_basis(p: PSD) -> PSD:
    """The distribution on the volume (q3) basis (ISO 9276-1 basis conversion when it is on another)."""
    return p if p.basis == "q3" else S.convert_basis(p, "q3")


def in_basis(p: PSD, basis: str) -> PSD:
    """``p`` on ``basis`` (``volume``, ``number`` or ``mass``), converted class by class (ISO 9276-1 Eq. 3:
    ΔQ_s,i ∝ ΔQ_r,i x_i^(s−r) at the class centre x_i), never through moment formulas of a log-normal."""
    code = BASIS_CODES[basis]
    return p if p.basis == code else S.convert_basis(p, code)


def source_basis_name(rec: dict, p: PSD | None) -> str | None:
    """The basis the file gave a record in, by name (``number``, ``volume``, ``mass`` ...)."""
    if rec.get("basis_name"):
        return rec["basis_name"]
    code = p.basis if p is not None else rec.get("basis")
    return BASIS_NAMES.get(code)


def _finite(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def resolve_interpolation(data, interpolation: str) -> str:
    """``"auto"``: the instrument family's own percentile convention; else ``interpolation`` itself."""
    return data.meta.get("percentiles", "linear") if interpolation == "auto" else interpolation


def _basis_stats(v: PSD, interp: str, centre: str) -> dict:
    s = S.summary(v, interp, centre)
    pre = _PREFIX[v.basis]
    return {"basis": v.basis, "interpolation": interp, "centre": centre,
            f"{pre}10_um": s["d10_um"], f"{pre}50_um": s["d50_um"], f"{pre}90_um": s["d90_um"],
            "d32_um": s["d32_um"], "d43_um": s["d43_um"], "span": s["span"],
            "d10_mean_um": s["d10_mean_um"], "uniformity": s["uniformity"], "modes_um": s["modes_um"],
            "vssa_m2_m3": s["vssa_m2_m3"], "mean_um": s["mean_um"], "sd_um": s["sd_um"],
            "skewness": _finite(s["skewness"]), "kurtosis": _finite(s["kurtosis"]),
            "folk_ward": {k[3:]: _finite(s[k]) for k in s if k.startswith("fw_")},
            "size_range_um": [s["size_min_um"], s["size_max_um"]], "n_classes": s["n_classes"]}


def record_stats(data, file: str, interpolation: str = "auto", centre: str = "geometric",
                 basis: str = "volume") -> list[dict]:
    """One statistics dict per record of the read file ``data`` (named ``file`` in the output); sizes in µm.

    A record with a distribution gets statistics on ``basis`` (``volume``: keys ``dv10_um`` ..; ``number``:
    ``dn10_um`` ..), converted class by class from what the file gave when that differs (``source_basis``
    is the code, ``source_basis_name`` its name, ``basis_name`` the basis of the statistics); a record with
    reported statistics only gets ``None`` for them and its ``reported`` values.
    """
    interp = resolve_interpolation(data, interpolation)
    out = []
    code = BASIS_CODES[basis]
    own = not data.table.empty and code in set(data.table["basis"].unique())
    dists = {p.record: p for p in data.distributions(code if own else None)}
    for rec in data.records:
        r = rec["record"]
        base = {"file": file, "format": data.meta.get("format"), "name": rec.get("name", ""), "record": r}
        p = dists.get(r)
        if p is None:
            base.update({**STATISTICS_ONLY, "reported": rec.get("reported", {})})
        else:
            st = _basis_stats(in_basis(p, basis), interp, centre)
            base.update({"basis": st.pop("basis"), "basis_name": basis, "source_basis": p.basis,
                         "source_basis_name": source_basis_name(rec, p), **st, "reported": rec.get("reported", {})})
        out.append(base)
    return out
