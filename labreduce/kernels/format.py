"""The kernel file: a versioned JSON document of attrition kernels with units, uncertainty, validity, provenance.

The format is documented in ``docs/kernels.md`` and described by the JSON schema shipped in
``labreduce/kernels/schema/kernels-v1.schema.json``. :func:`check` does everything the schema can say and what it
cannot (units pint can parse, dimensions that depend on fitted exponents, symmetric positive semi-definite
covariance); :func:`load` refuses a file with any error, naming the field.

Parameters are quantities at the boundary (value + unit string); inside, :attr:`Kernel.params_si` holds plain SI
floats.
"""
from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np

from labreduce import __version__
from labreduce.core.errors import InputError
from labreduce.kernels.types import SOURCES, TYPES, KernelType
from labreduce.core.units import Q_

FORMAT = "labreduce-kernels"
SCHEMA_VERSION = 1
DIMENSIONLESS_ALIASES = {"", "-", "1", "dimensionless", "none"}


# ---------------------------------------------------------------------------------------------------- problems

@dataclass
class Problem:
    """One thing wrong (``level="error"``) or worth saying (``"warning"``) about a kernel document."""

    field: str
    message: str
    level: str = "error"
    expected: str | None = None
    got: Any = None

    def to_dict(self) -> dict:
        return {"field": self.field, "message": self.message, "level": self.level, "expected": self.expected,
                "got": None if self.got is None else str(self.got)}

    def to_error(self, file=None) -> InputError:
        return InputError(self.message, file=file, field=self.field, expected=self.expected, got=self.got)

    def __str__(self) -> str:
        s = f"{self.level}: field '{self.field}': {self.message}"
        if self.expected:
            s += f"; expected {self.expected}"
        if self.got is not None:
            s += f", got {str(self.got)[:80]!r}"
        return s


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _unit_text(u) -> str:
    return "" if u is None else str(u).strip()


def unit_factor(unit: str) -> float:
    """SI value of one ``unit`` (multiplicative units only); raises on an unknown unit."""
    u = _unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return 1.0
    q = Q_(1.0, u)
    if not q._is_multiplicative:
        raise ValueError(f"offset unit '{u}' not allowed for a parameter")
    return float(q.to_base_units().magnitude)


def _scale(value: float, factor: float) -> float:
    """value × factor, dividing by the reciprocal when it is a whole number (80 µm -> 8e-05, not
    7.999999999999999e-05), so decimal prefixes convert to the nearest float."""
    if 0 < abs(factor) < 1:
        r = 1.0 / factor
        rr = round(r)
        if rr != 0 and abs(r - rr) <= 1e-9 * abs(r):
            return value / rr
    return value * factor


def parse_dimension(unit: str) -> dict:
    """Pint dimensionality of ``unit`` as a plain dict (``{}`` for dimensionless); raises on an unknown unit."""
    u = _unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return {}
    q = Q_(1.0, u)
    return {k: float(v) for k, v in dict(q.dimensionality).items() if v != 0}


def _to_si(value: float, unit: str) -> float:
    u = _unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return float(value)
    q = Q_(1.0, u)
    if not q._is_multiplicative:  # degC and the like: let pint add the offset
        return float(Q_(value, u).to_base_units().magnitude)
    return float(_scale(float(value), float(q.to_base_units().magnitude)))


def same_dimension(a: Mapping, b: Mapping, tol: float = 1e-5) -> bool:
    """Equal dimensions. The tolerance (relative, 1e-5) lets a unit written with a fitted exponent rounded to six
    significant digits (``kg*s^0.751235*m^-2.13``) match the full-precision exponent it was written from."""
    keys = set(a) | set(b)
    return all(abs(float(a.get(k, 0.0)) - float(b.get(k, 0.0))) <= tol * max(1.0, abs(float(b.get(k, 0.0))))
               for k in keys)


def format_dimension(d: Mapping) -> str:
    if not d:
        return "dimensionless"
    sym = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[temperature]": "K"}
    parts = []
    for k, v in d.items():
        v = float(v)
        p = sym.get(k, k)
        parts.append(p if v == 1 else f"{p}^{v:g}")
    return " ".join(parts)


def _check_unit(path: str, unit, expected_dim: dict | None, problems: list[Problem]) -> dict | None:
    """Parse ``unit``; append a problem when unknown or of the wrong dimension. Returns its dimension."""
    if unit is not None and not isinstance(unit, str):
        problems.append(Problem(path, "unit must be a string pint can parse", expected="e.g. 'm/s'", got=unit))
        return None
    try:
        dim = parse_dimension(unit)
    except Exception:  # pint raises several types for unparsable strings
        problems.append(Problem(path, f"unknown unit '{unit}'", expected="a unit pint can parse (e.g. 'um', "
                                "'kg/m^3', 'm^2/J', 'dimensionless')", got=unit))
        return None
    if expected_dim is not None and not same_dimension(dim, expected_dim):
        problems.append(Problem(path, f"wrong dimension: '{unit}' is {format_dimension(dim)}",
                                expected=format_dimension(expected_dim), got=unit))
        return None
    return dim


# ---------------------------------------------------------------------------------------------------- check

def check(doc: Any) -> list[Problem]:
    """All problems of a kernel document (a parsed JSON object), errors and warnings, in document order.

    Checks the format name and schema version (a version newer than this labreduce reads is refused), every
    kernel's type, material, equation, source, its parameters (a number and a unit pint parses, of the dimension the
    type requires, required ones present), its covariance (names, square, symmetric, positive semi-definite) and
    validity ranges (min <= max, units of the input's dimension).
    """
    problems: list[Problem] = []
    if not isinstance(doc, dict):
        return [Problem("$", "a kernel file is a JSON object", expected="{...}", got=type(doc).__name__)]
    fmt = doc.get("format")
    if fmt != FORMAT:
        problems.append(Problem("format", "not a labreduce kernel file", expected=f"'{FORMAT}'", got=fmt))
    ver = doc.get("schema_version")
    if ver is None:
        problems.append(Problem("schema_version", "missing schema version", expected=str(SCHEMA_VERSION)))
    elif not isinstance(ver, int) or isinstance(ver, bool):
        problems.append(Problem("schema_version", "schema version must be an integer", expected=str(SCHEMA_VERSION),
                                got=ver))
    elif ver > SCHEMA_VERSION:
        problems.append(Problem("schema_version", f"schema version {ver} is from the future: this labreduce "
                                f"({__version__}) reads version {SCHEMA_VERSION} and older; upgrade labreduce",
                                expected=f"<= {SCHEMA_VERSION}", got=ver))
    elif ver < 1:
        problems.append(Problem("schema_version", "invalid schema version", expected=f"1..{SCHEMA_VERSION}", got=ver))
    prov = doc.get("provenance")
    if prov is not None and not isinstance(prov, dict):
        problems.append(Problem("provenance", "provenance must be an object", got=type(prov).__name__))
    elif isinstance(prov, dict):
        _check_raw_files("provenance.raw_files", prov.get("raw_files"), problems)
    kernels = doc.get("kernels")
    if not isinstance(kernels, list):
        problems.append(Problem("kernels", "missing list of kernels", expected="a list", got=kernels))
        return problems
    if not kernels:
        problems.append(Problem("kernels", "the file holds no kernel", level="warning"))
    names: dict[str, int] = {}
    for i, k in enumerate(kernels):
        problems += check_kernel(k, where=f"kernels[{i}]")
        if isinstance(k, dict):
            name = k.get("name") if isinstance(k.get("name"), str) and k.get("name") else default_name(k)
            if name in names:
                problems.append(Problem(f"kernels[{i}].name", f"duplicate kernel name '{name}' (also "
                                        f"kernels[{names[name]}])", expected="unique names", got=name))
            names.setdefault(name, i)
    return problems


def _check_raw_files(path: str, rf, problems: list[Problem]) -> None:
    if rf is None:
        return
    if not isinstance(rf, list):
        problems.append(Problem(path, "raw_files must be a list of {path, sha256}", got=type(rf).__name__))
        return
    for j, r in enumerate(rf):
        if not isinstance(r, dict) or not isinstance(r.get("path"), str):
            problems.append(Problem(f"{path}[{j}]", "raw file entry needs a path", expected="{path, sha256}", got=r))
            continue
        h = r.get("sha256")
        if h is not None and (not isinstance(h, str) or len(h) != 64
                              or any(c not in "0123456789abcdef" for c in h.lower())):
            problems.append(Problem(f"{path}[{j}].sha256", "not a SHA-256 hex digest", expected="64 hex digits",
                                    got=h))


def default_name(entry: Mapping) -> str:
    return f"{entry.get('type')}:{entry.get('material')}"


def check_kernel(k: Any, where: str = "kernel") -> list[Problem]:
    """Problems of one kernel entry (see :func:`check`)."""
    P: list[Problem] = []
    if not isinstance(k, dict):
        return [Problem(where, "a kernel is a JSON object", got=type(k).__name__)]
    t = k.get("type")
    kt: KernelType | None = TYPES.get(t) if isinstance(t, str) else None
    if kt is None:
        P.append(Problem(f"{where}.type", "unknown kernel type", expected=" | ".join(TYPES), got=t))
    for key in ("material", "equation"):
        v = k.get(key)
        if not isinstance(v, str) or not v.strip():
            P.append(Problem(f"{where}.{key}", f"missing {key}", expected="a non-empty string", got=v))
    src = k.get("source")
    if src not in SOURCES:
        P.append(Problem(f"{where}.source", "unknown source", expected=" | ".join(SOURCES), got=src))
    name = k.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        P.append(Problem(f"{where}.name", "name must be a non-empty string", got=name))
    if "notes" in k and k["notes"] is not None and not isinstance(k["notes"], str):
        P.append(Problem(f"{where}.notes", "notes must be text", got=k["notes"]))
    params = k.get("parameters")
    if not isinstance(params, dict) or not params:
        P.append(Problem(f"{where}.parameters", "missing parameters", expected="{name: {value, unit}}", got=params))
        return P
    # values first (dimensions of c_jet / c_cyc depend on the exponents)
    si: dict[str, float] = {}
    bad: set[str] = set()
    for pname, p in params.items():
        pw = f"{where}.parameters.{pname}"
        if not isinstance(p, dict):
            P.append(Problem(pw, "a parameter is {value, unit}", expected="{\"value\": number, \"unit\": str}",
                             got=p))
            bad.add(pname)
            continue
        v = p.get("value")
        if v is None:
            P.append(Problem(f"{pw}.value", "missing value", expected="a number"))
            bad.add(pname)
            continue
        if not _is_number(v) or not math.isfinite(float(v)):
            P.append(Problem(f"{pw}.value", "value must be a finite number", expected="a number", got=v))
            bad.add(pname)
            continue
        if p.get("unit") is None:
            P.append(Problem(f"{pw}.unit", "missing unit", expected="a unit string ('dimensionless' for "
                             "exponents)"))
            bad.add(pname)
            continue
        se = p.get("stderr")
        if se is not None and (not _is_number(se) or not math.isfinite(float(se)) or float(se) < 0):
            P.append(Problem(f"{pw}.stderr", "stderr must be a non-negative number or null", got=se))
        if p.get("source") is not None and not isinstance(p.get("source"), str):
            P.append(Problem(f"{pw}.source", "source must be text", got=p.get("source")))
        try:
            si[pname] = _to_si(float(v), p["unit"])
        except Exception:
            pass  # reported by the dimension check below
    if kt is not None:
        for pname, p in params.items():
            if pname in bad:
                continue
            spec = kt.param(pname)
            pw = f"{where}.parameters.{pname}.unit"
            if spec is None:
                P.append(Problem(f"{where}.parameters.{pname}", f"parameter not used by a {kt.name} kernel "
                                 "(kept, not evaluated)", level="warning",
                                 expected=", ".join(kt.param_names)))
                _check_unit(pw, p.get("unit"), None, P)
                continue
            if callable(spec.dimension):
                if any(d not in si or d in bad for d in spec.depends_on):
                    continue  # the exponent it depends on is missing/bad: reported elsewhere
                dim = spec.dimension(si)
            else:
                dim = spec.dimension
            _check_unit(pw, p.get("unit"), dim, P)
        groups = kt.required
        present = {n for n in params if n not in bad}
        if not any(all(n in present for n in g) for g in groups):
            best = min(groups, key=lambda g: (sum(n not in present for n in g), -sum(n in present for n in g)))
            for n in best:
                if n not in params:
                    alt = ""
                    if len(groups) > 1:
                        alt = " (or give " + " / ".join("{" + ", ".join(g) + "}" for g in groups if g != best) + ")"
                    P.append(Problem(f"{where}.parameters.{n}", f"missing parameter '{n}' of a {kt.name} kernel"
                                     + alt, expected=kt.param(n).meaning))
        _check_physical(kt, si, where, P)
    _check_covariance(k.get("covariance"), params, bad, f"{where}.covariance", P)
    _check_validity(k.get("validity"), kt, f"{where}.validity", P)
    prov = k.get("provenance")
    if prov is not None:
        if not isinstance(prov, dict):
            P.append(Problem(f"{where}.provenance", "provenance must be an object", got=type(prov).__name__))
        else:
            _check_raw_files(f"{where}.provenance.raw_files", prov.get("raw_files"), P)
    return P


def _check_physical(kt: KernelType, si: Mapping[str, float], where: str, P: list[Problem]) -> None:
    """Values the equations cannot take (negative size, density, shape parameters, weights outside [0, 1])."""
    positive = {"alpha_H_Kc2", "rho_p", "d_max", "d_or_ref", "u_jet0"}
    for n in positive & set(si):
        if si[n] <= 0:
            P.append(Problem(f"{where}.parameters.{n}.value", f"{n} must be positive", expected="> 0", got=si[n]))
    for n in ("e_a1", "e_b1", "e_a2", "e_b2"):
        if n in si and si[n] < 0:
            P.append(Problem(f"{where}.parameters.{n}.value", "beta shape parameters must be >= 0", got=si[n]))
    if "beta" in si and not 0.0 <= si["beta"] <= 1.0:
        P.append(Problem(f"{where}.parameters.beta.value", "mixture weight outside [0, 1]", expected="0..1",
                         got=si["beta"]))
    if kt.name == "jet" and "x" in si and si["x"] <= 0:
        P.append(Problem(f"{where}.parameters.x.value", "jet velocity exponent must be positive", got=si["x"]))
    if kt.name == "cyclone" and "exp_u" in si and si["exp_u"] <= 0:
        P.append(Problem(f"{where}.parameters.exp_u.value", "velocity exponent must be positive", got=si["exp_u"]))


def _check_covariance(cov, params, bad, where: str, P: list[Problem]) -> None:
    if cov is None:
        return
    if not isinstance(cov, dict):
        P.append(Problem(where, "covariance must be {names, matrix}", got=type(cov).__name__))
        return
    names, m = cov.get("names"), cov.get("matrix")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        P.append(Problem(f"{where}.names", "covariance needs the list of parameter names", got=names))
        return
    for n in names:
        if n not in params:
            P.append(Problem(f"{where}.names", f"covariance names '{n}', which is not a parameter of this kernel",
                             expected=", ".join(params), got=n))
    if len(set(names)) != len(names):
        P.append(Problem(f"{where}.names", "repeated name in covariance", got=names))
    n = len(names)
    if (not isinstance(m, list) or len(m) != n
            or not all(isinstance(r, list) and len(r) == n for r in m)):
        P.append(Problem(f"{where}.matrix", f"covariance matrix must be {n}x{n}", expected=f"{n} rows of {n}",
                         got=m))
        return
    if not all(_is_number(x) and math.isfinite(float(x)) for r in m for x in r):
        P.append(Problem(f"{where}.matrix", "covariance entries must be finite numbers", got=m))
        return
    a = np.asarray(m, dtype=float)
    if n == 0:
        return
    scale = max(float(np.max(np.abs(np.diag(a)))), 1e-300)
    if not np.allclose(a, a.T, rtol=1e-8, atol=1e-12 * scale):
        P.append(Problem(f"{where}.matrix", "covariance matrix is not symmetric", got=m))
        return
    if np.any(np.diag(a) < 0):
        P.append(Problem(f"{where}.matrix", "negative variance on the diagonal", got=list(np.diag(a))))
        return
    # PSD in the correlation scale (the raw matrix mixes units of very different size)
    d = np.sqrt(np.where(np.diag(a) > 0, np.diag(a), 1.0))
    corr = a / np.outer(d, d)
    if np.min(np.linalg.eigvalsh(corr)) < -1e-8:
        P.append(Problem(f"{where}.matrix", "covariance matrix is not positive semi-definite", got=m))


def _check_validity(val, kt: KernelType | None, where: str, P: list[Problem]) -> None:
    if val is None:
        return
    if not isinstance(val, dict):
        P.append(Problem(where, "validity must be {quantity: {min, max, unit}}", got=type(val).__name__))
        return
    for q, r in val.items():
        qw = f"{where}.{q}"
        if not isinstance(r, dict):
            P.append(Problem(qw, "a validity range is {min, max, unit}", got=r))
            continue
        lo, hi = r.get("min"), r.get("max")
        for key, v in (("min", lo), ("max", hi)):
            if v is not None and (not _is_number(v) or not math.isfinite(float(v))):
                P.append(Problem(f"{qw}.{key}", "range bound must be a finite number or null", got=v))
        if lo is None and hi is None:
            P.append(Problem(qw, "validity range needs min or max", expected="{min, max, unit}"))
        expected = None
        if kt is not None:
            spec = kt.input(q)
            if spec is not None:
                expected = spec.dimension
            elif q in kt.extra_validity:
                expected = kt.extra_validity[q]
            else:
                P.append(Problem(qw, f"'{q}' is not an input of a {kt.name} kernel; the range is kept but not "
                                 "checked at evaluation", level="warning", expected=", ".join(kt.input_names)))
        if r.get("unit") is None:
            P.append(Problem(f"{qw}.unit", "missing unit", expected="a unit string"))
            continue
        _check_unit(f"{qw}.unit", r.get("unit"), expected, P)
        if _is_number(lo) and _is_number(hi) and float(lo) > float(hi):
            P.append(Problem(qw, "min is greater than max", got=f"{lo} > {hi}"))


def errors(problems: Iterable[Problem]) -> list[Problem]:
    return [p for p in problems if p.level == "error"]


# ---------------------------------------------------------------------------------------------------- objects

@dataclass
class Parameter:
    """A kernel parameter as written in the file: value in ``unit``, optional standard error and source."""

    value: float
    unit: str
    stderr: float | None = None
    source: str | None = None

    @property
    def quantity(self):
        """The value as a pint quantity."""
        u = _unit_text(self.unit)
        return Q_(self.value, "dimensionless" if u.lower() in DIMENSIONLESS_ALIASES else u)

    @property
    def si(self) -> float:
        return _to_si(self.value, self.unit)

    @property
    def stderr_si(self) -> float | None:
        return None if self.stderr is None else _scale(self.stderr, unit_factor(self.unit))

    def to_dict(self) -> dict:
        d = {"value": float(self.value), "unit": self.unit}
        if self.stderr is not None:
            d["stderr"] = float(self.stderr)
        if self.source:
            d["source"] = self.source
        return d


@dataclass
class Kernel:
    """One attrition kernel: type, material, equation, parameters (with units), covariance, validity, provenance.

    Attributes
    ----------
    params_si : dict
        Parameter values as plain floats in SI base units (what the models use).
    covariance_si : (list of names, ndarray) or None
        Covariance converted to SI (entry ij scaled by the SI factors of parameters i and j).
    validity_si : dict
        ``{quantity: (min, max)}`` in SI (None for an open bound).
    """

    type: str
    material: str
    equation: str
    parameters: dict[str, Parameter]
    covariance: dict | None = None
    validity: dict[str, dict] = field(default_factory=dict)
    source: str = "fit"
    notes: str = ""
    name: str | None = None
    provenance: dict = field(default_factory=dict)

    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        if not self.name:
            self.name = f"{self.type}:{self.material}"

    def _cached(self, what: str, compute):
        """SI views are cached (pint conversions are slow) and recomputed when a parameter or range changes."""
        key = (tuple((n, p.value, p.unit, p.stderr) for n, p in self.parameters.items()),
               tuple((q, r.get("min"), r.get("max"), r.get("unit")) for q, r in self.validity.items()),
               None if self.covariance is None else repr(self.covariance))
        hit = self._cache.get(what)
        if hit is not None and hit[0] == key:
            return hit[1]
        value = compute()
        self._cache[what] = (key, value)
        return value

    # -- conversion --
    @classmethod
    def from_dict(cls, entry: Mapping, where: str = "kernel", file=None) -> "Kernel":
        """Build from a kernel entry dict, refusing it (``InputError`` naming the field) on any error."""
        errs = errors(check_kernel(dict(entry), where=where))
        if errs:
            raise errs[0].to_error(file)
        e = copy.deepcopy(dict(entry))
        params = {n: Parameter(float(p["value"]), _unit_text(p.get("unit")),
                               None if p.get("stderr") is None else float(p["stderr"]), p.get("source"))
                  for n, p in e["parameters"].items()}
        return cls(type=e["type"], material=e["material"], equation=e["equation"], parameters=params,
                   covariance=e.get("covariance"), validity=e.get("validity") or {}, source=e["source"],
                   notes=e.get("notes") or "", name=e.get("name"), provenance=e.get("provenance") or {})

    def to_dict(self) -> dict:
        d = {"type": self.type, "name": self.name, "material": self.material, "equation": self.equation,
             "parameters": {n: p.to_dict() for n, p in self.parameters.items()}}
        if self.covariance is not None:
            d["covariance"] = {"names": list(self.covariance["names"]),
                               "matrix": [[float(x) for x in r] for r in self.covariance["matrix"]]}
        d["validity"] = {q: dict(r) for q, r in self.validity.items()}
        d["source"] = self.source
        d["notes"] = self.notes
        if self.provenance:
            d["provenance"] = self.provenance
        return d

    # -- SI views --
    @property
    def kind(self) -> KernelType:
        return TYPES[self.type]

    @property
    def params_si(self) -> dict[str, float]:
        return dict(self._cached("params_si", lambda: {n: p.si for n, p in self.parameters.items()}))

    @property
    def quantities(self) -> dict:
        """Parameters as pint quantities."""
        return {n: p.quantity for n, p in self.parameters.items()}

    @property
    def stderr_si(self) -> dict[str, float | None]:
        return {n: p.stderr_si for n, p in self.parameters.items()}

    def standard_errors(self) -> dict[str, float | None]:
        """Standard error of each parameter in its file unit: ``stderr`` when given, else the square root of the
        covariance diagonal, else None."""
        out = {n: p.stderr for n, p in self.parameters.items()}
        if self.covariance is not None:
            for i, n in enumerate(self.covariance["names"]):
                if out.get(n) is None:
                    out[n] = math.sqrt(max(float(self.covariance["matrix"][i][i]), 0.0))
        return out

    @property
    def covariance_si(self):
        if self.covariance is None:
            return None
        names = list(self.covariance["names"])
        f = np.array([unit_factor(self.parameters[n].unit) for n in names])
        return names, np.asarray(self.covariance["matrix"], dtype=float) * np.outer(f, f)

    @property
    def validity_si(self) -> dict[str, tuple[float | None, float | None]]:
        return dict(self._cached("validity_si", self._validity_si))

    def _validity_si(self) -> dict:
        out = {}
        for q, r in self.validity.items():
            u = r.get("unit")
            lo = None if r.get("min") is None else _to_si(float(r["min"]), u)
            hi = None if r.get("max") is None else _to_si(float(r["max"]), u)
            out[q] = (lo, hi)
        return out

    def with_units(self, units: Mapping[str, str]) -> "Kernel":
        """A copy with parameters (and their stderr and covariance) re-expressed in ``units`` ({name: unit})."""
        k = copy.deepcopy(self)
        k._cache = {}
        ratio = {}
        for n, u in units.items():
            if n not in k.parameters:
                raise KeyError(n)
            p = k.parameters[n]
            r = unit_factor(p.unit) / unit_factor(u)
            if not same_dimension(parse_dimension(p.unit), parse_dimension(u)):
                raise InputError(f"cannot express {n} in '{u}'", field=f"parameters.{n}.unit", got=p.unit)
            ratio[n] = r
            k.parameters[n] = Parameter(p.value * r, u, None if p.stderr is None else p.stderr * r, p.source)
        if k.covariance is not None and ratio:
            names = k.covariance["names"]
            f = np.array([ratio.get(n, 1.0) for n in names])
            k.covariance = {"names": list(names),
                            "matrix": (np.asarray(k.covariance["matrix"], float) * np.outer(f, f)).tolist()}
        return k

    def evaluate(self, strict: bool = False, **inputs):
        from labreduce.kernels.evaluate import evaluate

        return evaluate(self, strict=strict, **inputs)

    def report(self) -> str:
        lines = [f"[[{self.name}]] {self.type} kernel, {self.material}, {self.equation} (source: {self.source})"]
        for n, p in self.parameters.items():
            se = f" +/- {p.stderr:.4g}" if p.stderr is not None else ""
            src = f"  [{p.source}]" if p.source else ""
            lines.append(f"    {n:<12} = {p.value:.6g}{se} {p.unit}{src}")
        for q, r in self.validity.items():
            lines.append(f"    valid {q}: {r.get('min')} .. {r.get('max')} {r.get('unit')}")
        if self.notes:
            lines.append(f"    notes: {self.notes}")
        return "\n".join(lines)


@dataclass
class KernelSet:
    """The kernels of one campaign (or the thesis), with the file's provenance."""

    kernels: list[Kernel] = field(default_factory=list)
    provenance: dict = field(default_factory=dict)
    created: str | None = None
    labreduce_version: str = __version__
    schema_version: int = SCHEMA_VERSION
    warnings: list[Problem] = field(default_factory=list)

    def __iter__(self) -> Iterator[Kernel]:
        return iter(self.kernels)

    def __len__(self) -> int:
        return len(self.kernels)

    def __getitem__(self, name: str) -> Kernel:
        return self.get(name)

    @property
    def names(self) -> list[str]:
        return [k.name for k in self.kernels]

    def get(self, name: str) -> Kernel:
        for k in self.kernels:
            if k.name == name:
                return k
        raise KeyError(f"no kernel named '{name}' (have: {', '.join(self.names) or 'none'})")

    def find(self, type: str, material: str | None = None, name: str | None = None) -> Kernel:
        """The one kernel of ``type`` (and ``material``/``name`` when given); InputError when none or several."""
        ks = [k for k in self.kernels if k.type == type and (material is None or k.material == material)
              and (name is None or k.name == name)]
        if len(ks) == 1:
            return ks[0]
        what = f"{type} kernel" + (f" for {material}" if material else "") + (f" named {name}" if name else "")
        if not ks:
            raise InputError(f"no {what} in the kernel set", field="kernels",
                             expected=what, got=", ".join(self.names) or "none")
        raise InputError(f"several {what}s in the kernel set; name one", field="kernels",
                         got=", ".join(k.name for k in ks))

    def of_type(self, type: str) -> list[Kernel]:
        return [k for k in self.kernels if k.type == type]

    def select(self, type: str | None = None, material: str | None = None, source: str | None = None
               ) -> list[Kernel]:
        """The kernels matching every criterion given."""
        return [k for k in self.kernels if (type is None or k.type == type)
                and (material is None or k.material == material) and (source is None or k.source == source)]

    def pick(self, type: str, material: str | None = None,
             prefer: tuple[str, ...] = ("fit", "thesis", "simulation")) -> Kernel | None:
        """The kernel a model should use for ``type`` (and ``material``): measured fits before thesis values
        before simulations; ``None`` when the set has none. InputError when two of the same preferred source
        remain (name one with :meth:`get`)."""
        for src in prefer:
            ks = self.select(type, material, src)
            if len(ks) == 1:
                return ks[0]
            if len(ks) > 1:
                raise InputError(f"several {type} kernels from '{src}'" + (f" for {material}" if material else "")
                                 + "; name one", field="kernels", got=", ".join(k.name for k in ks))
        return None

    def to_dict(self) -> dict:
        return {"format": FORMAT, "schema_version": SCHEMA_VERSION,
                "created": self.created, "labreduce_version": self.labreduce_version,
                "provenance": self.provenance, "kernels": [k.to_dict() for k in self.kernels]}

    def table(self):
        """One row per parameter: kernel, type, material, parameter, value, unit, stderr, SI value."""
        import pandas as pd

        rows = []
        for k in self.kernels:
            for n, p in k.parameters.items():
                rows.append({"kernel": k.name, "type": k.type, "material": k.material, "equation": k.equation,
                             "parameter": n, "value": p.value, "unit": p.unit, "stderr": p.stderr,
                             "value_si": p.si, "source": p.source or k.source})
        return pd.DataFrame(rows, columns=["kernel", "type", "material", "equation", "parameter", "value", "unit",
                                           "stderr", "value_si", "source"])

    def report(self) -> str:
        head = (f"labreduce kernel set: {len(self)} kernel(s), schema v{self.schema_version}, "
                f"written by labreduce {self.labreduce_version}" + (f" at {self.created}" if self.created else ""))
        return "\n".join([head] + [k.report() for k in self.kernels])


def utc_now() -> str | None:
    """Creation time to stamp a kernel file with: ``SOURCE_DATE_EPOCH`` (reproducible-builds.org convention) as
    ISO 8601 UTC, else None. A kernel file is a function of its inputs, so that a rerun of a campaign gives a
    byte-identical file; what it was made from is in its provenance (raw files with SHA-256, settings, version)."""
    import os

    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if not (epoch and epoch.strip().isdigit()):
        return None
    t = datetime.fromtimestamp(int(epoch), tz=timezone.utc)
    return t.replace(microsecond=0).isoformat().replace("+00:00", "Z")


# ---------------------------------------------------------------------------------------------------- I/O

def from_dict(doc: Any, file=None) -> KernelSet:
    """Build a :class:`KernelSet` from a parsed document; refuses (InputError, field named) on any error."""
    problems = check(doc)
    errs = errors(problems)
    if errs:
        raise errs[0].to_error(file)
    ks = [Kernel.from_dict(k, where=f"kernels[{i}]", file=file) for i, k in enumerate(doc["kernels"])]
    return KernelSet(kernels=ks, provenance=doc.get("provenance") or {}, created=doc.get("created"),
                     labreduce_version=doc.get("labreduce_version") or "unknown",
                     schema_version=doc["schema_version"],
                     warnings=[p for p in problems if p.level == "warning"])


def read_document(path: str | Path) -> dict:
    """Parse a kernel file's JSON (InputError when unreadable or not JSON)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("kernel file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read kernel file: {e}", file=path) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"not valid JSON: {e.msg}", file=path, row=e.lineno, expected="a JSON kernel file") \
            from None


def load(path: str | Path) -> KernelSet:
    """Read and validate a kernel file; returns a :class:`KernelSet` with SI views of every parameter."""
    return from_dict(read_document(path), file=path)


def dump(ks: KernelSet, path: str | Path) -> Path:
    """Validate and write ``ks`` atomically as JSON (the file is never left half written)."""
    from labreduce.core.io import write_json

    doc = ks.to_dict()
    errs = errors(check(doc))
    if errs:
        raise errs[0].to_error(path)
    return write_json(path, doc)


def from_entries(entries: Iterable[Mapping], provenance: Mapping | None = None,
                 kernel_provenance: Mapping | None = None) -> KernelSet:
    """Wrap kernel entries (``ReductionResult.kernels()`` dicts) into a :class:`KernelSet`.

    Missing names become ``type:material`` (deduplicated with ``#2``, ``#3``); ``kernel_provenance`` is merged into
    each kernel's ``provenance``.
    """
    out: list[Kernel] = []
    seen: dict[str, int] = {}
    for i, e in enumerate(entries):
        e = copy.deepcopy(dict(e))
        base = e.get("name") or default_name(e)
        seen[base] = seen.get(base, 0) + 1
        e["name"] = base if seen[base] == 1 else f"{base}#{seen[base]}"
        if kernel_provenance:
            e["provenance"] = {**dict(kernel_provenance), **(e.get("provenance") or {})}
        out.append(Kernel.from_dict(e, where=f"kernels[{i}]"))
    return KernelSet(kernels=out, provenance=dict(provenance or {}), created=utc_now())


def schema_problems(doc: Any) -> list[Problem]:
    """Problems found by validating ``doc`` against the shipped JSON schema (empty when ``jsonschema`` is not
    installed; :func:`check` covers everything the schema says and more)."""
    try:
        import jsonschema
    except ImportError:  # optional: the schema is for other people's tools
        return []
    schema_file = Path(__file__).with_name("schema") / f"kernels-v{SCHEMA_VERSION}.schema.json"
    schema = json.loads(schema_file.read_text(encoding="utf-8"))
    v = jsonschema.Draft202012Validator(schema)
    out = []
    for e in sorted(v.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))):
        path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in e.absolute_path).lstrip(".") or "$"
        out.append(Problem(path, f"schema: {e.message}"))
    return out
