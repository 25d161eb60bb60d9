"""Checks of a kernel document: everything the JSON schema can say and what it cannot.

Units pint can parse, dimensions that depend on fitted exponents (from the kernel type's record in
:mod:`labreduce.kernels.types`), values the equations cannot take, symmetric positive semi-definite covariance,
validity ranges. Each finding is a :class:`Problem` naming the field.
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from labreduce import __version__
from labreduce.core.errors import InputError
from labreduce.kernels.spec import FORMAT, SCHEMA_VERSION, SOURCES, KernelType
from labreduce.kernels.types import TYPES
from labreduce.kernels.units import format_dimension, is_number, parse_dimension, same_dimension, to_si

SCHEMA_FILE = Path(__file__).with_name("schema") / f"kernels-v{SCHEMA_VERSION}.schema.json"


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
    if not errors(problems):  # every kernel file read is validated against the shipped schema too (issue 18)
        problems += schema_problems(doc)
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
        if not is_number(v) or not math.isfinite(float(v)):
            P.append(Problem(f"{pw}.value", "value must be a finite number", expected="a number", got=v))
            bad.add(pname)
            continue
        if p.get("unit") is None:
            P.append(Problem(f"{pw}.unit", "missing unit", expected="a unit string ('dimensionless' for "
                             "exponents)"))
            bad.add(pname)
            continue
        se = p.get("stderr")
        if se is not None and (not is_number(se) or not math.isfinite(float(se)) or float(se) < 0):
            P.append(Problem(f"{pw}.stderr", "stderr must be a non-negative number or null", got=se))
        if p.get("source") is not None and not isinstance(p.get("source"), str):
            P.append(Problem(f"{pw}.source", "source must be text", got=p.get("source")))
        try:
            si[pname] = to_si(float(v), p["unit"])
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
    """Values the equations cannot take (each parameter's :class:`~labreduce.kernels.spec.Bound`)."""
    for spec in kt.params:
        if spec.bound is not None and spec.name in si and not spec.bound.allowed(si[spec.name]):
            P.append(Problem(f"{where}.parameters.{spec.name}.value", spec.bound.message.format(name=spec.name),
                             expected=spec.bound.expected, got=si[spec.name]))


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
    if not all(is_number(x) and math.isfinite(float(x)) for r in m for x in r):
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
            if v is not None and (not is_number(v) or not math.isfinite(float(v))):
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
        if is_number(lo) and is_number(hi) and float(lo) > float(hi):
            P.append(Problem(qw, "min is greater than max", got=f"{lo} > {hi}"))


def errors(problems: Iterable[Problem]) -> list[Problem]:
    return [p for p in problems if p.level == "error"]

def schema_document() -> dict:
    """The JSON schema of the format: the shipped file, with its kernel types and their required parameters (each
    type's :meth:`~labreduce.kernels.spec.KernelType.schema_part`) taken from :data:`TYPES`."""
    schema = json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))
    kernel = schema["$defs"]["kernel"]
    kernel["properties"]["type"]["enum"] = list(TYPES)
    kernel["allOf"] = [kt.schema_part() for kt in TYPES.values()]
    return schema


def write_schema(path: Path = SCHEMA_FILE) -> Path:
    """Rewrite the shipped schema file from :func:`schema_document` (after adding a kernel type)."""
    path.write_text(json.dumps(schema_document(), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


@functools.lru_cache(maxsize=1)
def _schema_validator():
    import jsonschema  # a runtime dependency, loaded only when a kernel file is validated (import cost)

    return jsonschema.Draft202012Validator(schema_document())


def schema_problems(doc: Any) -> list[Problem]:
    """Problems found by validating ``doc`` against the shipped JSON schema, each naming its field (``jsonschema``
    is a runtime dependency: every user's ``kernels check`` and every kernel file read is validated)."""
    v = _schema_validator()
    out = []
    for e in sorted(v.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))):
        path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in e.absolute_path).lstrip(".") or "$"
        out.append(Problem(path, f"schema: {e.message}"))
    return out
