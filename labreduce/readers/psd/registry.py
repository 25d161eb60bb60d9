"""The PSD family of the reader registry: :func:`sniff` a file's format by content, :func:`read_psd` it.

The readers register themselves in their own modules (:mod:`labreduce.readers.registry`); :data:`READERS` is a
live view ``format name -> read function`` of the family. A file matching no signature is an
:class:`InputError` listing what was looked for.
"""
from __future__ import annotations

from collections.abc import Mapping

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSDData
from labreduce.readers import registry

FAMILY = "psd"


class _FamilyView(Mapping):
    """``format name -> read function`` of one family, in sniffing order (read-only, always current)."""

    def __init__(self, family: str):
        self.family = family

    def _members(self):
        return {r.name: r.read for r in registry.members(self.family)}

    def __getitem__(self, name):
        return self._members()[name]

    def __iter__(self):
        return iter(self._members())

    def __len__(self):
        return len(self._members())


READERS: Mapping = _FamilyView(FAMILY)


def sniff(path) -> str:
    """The format name of ``path`` (a key of :data:`READERS`), from its content."""
    return registry.sniff(path, FAMILY)


def read_psd(path, format: str | None = None) -> PSDData:
    """Read any supported PSD file; ``format`` forces a reader (a key of :data:`READERS`)."""
    fmt = format or sniff(path)
    if fmt not in READERS:
        raise InputError("unknown PSD format", file=path, expected=", ".join(READERS), got=fmt)
    label = registry.layout_label(registry.get(fmt, FAMILY, file=path))
    try:
        data = READERS[fmt](path)
    except InputError as e:
        # the layout the file was read as is named, so a near miss (truncated, a table missing) says which
        # layout it resembled as well as what is malformed and where
        if e.message.startswith("file not found"):
            raise e.located(file=str(path))
        raise InputError(f"read as {label}: {e.message}", file=e.file or str(path), sheet=e.sheet, row=e.row,
                         column=e.column, field=e.field, expected=e.expected, got=e.got) from None
    except (UnicodeDecodeError, IndexError, KeyError, StopIteration, ValueError, TypeError) as e:
        # a layout that matched the signature but broke the reader: damaged or shifted
        raise InputError(f"damaged file read as {label} ({type(e).__name__})", file=path,
                         expected=f"the complete {fmt} layout") from None
    data.meta.setdefault("format", fmt)
    # the reader's declared percentile convention travels with the data (psd.samples reads it for "auto")
    data.meta.setdefault("percentiles", registry.native_percentiles(data.meta["format"]))
    return data


def native_interpolation(data: PSDData) -> str:
    """The percentile interpolation of the software that wrote ``data`` (its reader's declared convention)."""
    return registry.native_percentiles(data.meta.get("format"))
