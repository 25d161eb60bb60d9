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
from pathlib import Path
from typing import Any, Iterable, Mapping

from labreduce.core.errors import InputError
from labreduce.core.io import loads_json_input, write_json
from labreduce.kernels.check import check, default_name, errors
from labreduce.kernels.model import Kernel, KernelSet, utc_now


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
    return loads_json_input(text, file=path, what="JSON kernel file")  # depth and integer size bounded


def load(path: str | Path) -> KernelSet:
    """Read and validate a kernel file; returns a :class:`KernelSet` with SI views of every parameter."""
    return from_dict(read_document(path), file=path)


def dump(ks: KernelSet, path: str | Path) -> Path:
    """Validate and write ``ks`` atomically as JSON (the file is never left half written)."""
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


