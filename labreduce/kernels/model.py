"""The kernel objects: :class:`Parameter` (value + unit), :class:`Kernel` (one attrition kernel with its SI views)
and :class:`KernelSet` (the kernels of a campaign or of the thesis, with the file's provenance).
"""
from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Iterator, Mapping

import numpy as np

from labreduce import __version__
from labreduce.core.errors import InputError
from labreduce.core.units import Q_, check_unit_string
from labreduce.kernels.check import Problem, check_kernel, errors
from labreduce.kernels.evaluate import evaluate
from labreduce.kernels.spec import FORMAT, SCHEMA_VERSION, KernelType
from labreduce.kernels.types import TYPES
from labreduce.kernels.units import DIMENSIONLESS_ALIASES, parse_dimension, same_dimension, scale_exact, to_si, \
    unit_factor, unit_text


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
        u = unit_text(self.unit)
        return Q_(self.value, "dimensionless" if u.lower() in DIMENSIONLESS_ALIASES else check_unit_string(u))

    @property
    def si(self) -> float:
        return to_si(self.value, self.unit)

    @property
    def stderr_si(self) -> float | None:
        return None if self.stderr is None else scale_exact(self.stderr, unit_factor(self.unit))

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
        params = {n: Parameter(float(p["value"]), unit_text(p.get("unit")),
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
            lo = None if r.get("min") is None else to_si(float(r["min"]), u)
            hi = None if r.get("max") is None else to_si(float(r["max"]), u)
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
        """The kernel at ``inputs`` (see :func:`labreduce.kernels.evaluate.evaluate`)."""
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
        import pandas as pd  # heavy; only this table view needs it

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
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if not (epoch and epoch.strip().isdigit()):
        return None
    t = datetime.fromtimestamp(int(epoch), tz=timezone.utc)
    return t.replace(microsecond=0).isoformat().replace("+00:00", "Z")

