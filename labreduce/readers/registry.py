"""One registry of instrument readers, filled by the reader modules themselves.

Every reader module declares its readers with :func:`register`::

    @register("horiba_la950", family="psd", priority=95, percentiles="log",
              signature="'Diameter(µm)' + 'q(%)' + 'UnderSize(%)' columns (Horiba LA-950/960 export)",
              sniff=lambda s: "undersize(%)" in s.header)
    def read_horiba(path) -> PSDData: ...

A :class:`Reader` record holds the format name, its family (``psd``, ``indentation``, ``dem``), the sniff test (a
predicate on a :class:`Sample` of the file's content, never its extension), its priority (lower is asked first,
so a specific signature can pre-empt a generic one), the instrument software's native percentile convention
(``linear``, ``log`` or ``pchip`` interpolation of the cumulative between class edges) and the read function.
:func:`sniff` asks the members of a family in priority order; a file matching none is an :class:`InputError`
listing every signature looked for, so the list in the message is never out of step with the code.

A file that is *almost* a known layout is not "unknown": each reader declares the ``marks`` of its layout (short
texts its files always hold, e.g. ``'UnderSize(%)'``). When no sniff test accepts a file, :func:`resemblance`
scores every reader by the share of its marks the file holds; the best partial match (at least
:data:`MIN_MARKS` marks and :data:`MIN_MARK_SHARE` of them) is named in the error with the marks that are missing, and its read
function is asked to read the file anyway so that its own message says what is malformed and on which row.

``labreduce.readers`` imports every reader module on import, so the registry is complete once any reader is
importable; adding a reader is writing its module (and its test), nothing else.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

from labreduce.core.errors import InputError
from labreduce.readers import text as T

#: Percentile conventions a reader may declare (the ``interpolation`` of :func:`labreduce.psd.stats.percentile`).
PERCENTILE_CONVENTIONS = ("linear", "log", "pchip")

#: How many leading lines of a text file the sniff tests see.
SNIFF_LINES = 80

#: A file "resembles" a layout when it holds at least this many of the layout's marks and at least
#: :data:`MIN_MARK_SHARE` of them (a header cut before its table still holds most of its statistics names).
MIN_MARKS = 2
MIN_MARK_SHARE = 0.4


@dataclass
class Sample:
    """What a sniff test sees of a file: its bytes, and (decoded on first use) its leading text lines.

    ``memo(key, make)`` caches a costly view (the rows of a workbook) so that several readers of one family
    sniffing the same zip open it once.
    """

    path: Path
    raw: bytes
    truncated: bool = False  # ``raw`` is only the head of a large file
    _memo: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def is_zip(self) -> bool:
        return self.raw.startswith(T.ZIP_MAGIC)

    @cached_property
    def lines(self) -> list[str]:
        """The first :data:`SNIFF_LINES` lines (decoding errors are the file's error, raised here; the head of a
        large file, possibly cut inside a character, is decoded as UTF-8 with replacement)."""
        if self.truncated:
            return T.split_lines(self.raw.decode("utf-8-sig", errors="replace"))[:SNIFF_LINES]
        text, _ = T.decode(T.drop_stray_nul(self.raw), file=self.path)
        return T.split_lines(text)[:SNIFF_LINES]

    @cached_property
    def first(self) -> str:
        """The first line, stripped."""
        return self.lines[0].strip() if self.lines else ""

    @cached_property
    def joined(self) -> str:
        return "\n".join(self.lines)

    @cached_property
    def header(self) -> str:
        """The first non-empty line, lower case with whitespace collapsed."""
        return T.norm_header(next((ln for ln in self.lines if ln.strip()), ""))

    def memo(self, key: str, make: Callable[[], Any]) -> Any:
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]


@dataclass(frozen=True)
class Reader:
    """A registered reader.

    Parameters
    ----------
    name : str
        Format name (``meta["format"]`` of what it reads), unique across families.
    family : str
        ``psd``, ``indentation``, ``dem`` ...: :func:`sniff` asks one family's members.
    read : callable
        ``read(path, **options)``; PSD readers return :class:`~labreduce.psd.distribution.PSDData`.
    sniff : callable or None
        ``sniff(sample) -> bool`` on a :class:`Sample`; None for readers chosen by name only.
    priority : int
        Lower is asked first (a specific signature before a generic one).
    signature : str
        What the sniff test looks for, in words (listed when a file matches nothing).
    percentiles : str
        The instrument software's native percentile interpolation (one of :data:`PERCENTILE_CONVENTIONS`).
    binary : bool
        The sniff test reads a zip workbook (only asked about zip files; text readers are not).
    marks : tuple of str
        Texts (case-insensitive) every file of the layout holds: what :func:`resemblance` scores a near miss by.
    """

    name: str
    family: str
    read: Callable[..., Any]
    sniff: Callable[[Sample], bool] | None
    priority: int
    signature: str
    percentiles: str = "linear"
    binary: bool = False
    marks: tuple[str, ...] = ()


_READERS: dict[str, Reader] = {}


def register(name: str, *, family: str, priority: int, signature: str, sniff: Callable[[Sample], bool] | None,
             percentiles: str = "linear", binary: bool = False, marks: tuple[str, ...] = ()):
    """Decorator: register the decorated read function as reader ``name`` (see :class:`Reader`)."""
    if percentiles not in PERCENTILE_CONVENTIONS:
        raise ValueError(f"reader {name}: percentiles must be one of {PERCENTILE_CONVENTIONS}")

    def deco(read):
        old = _READERS.get(name)
        if old is not None and old.read.__qualname__ != read.__qualname__:
            raise ValueError(f"reader name {name!r} registered twice ({old.read.__module__}, {read.__module__})")
        _READERS[name] = Reader(name, family, read, sniff, priority, signature, percentiles, binary,
                                tuple(marks))
        return read

    return deco


def members(family: str | None = None) -> list[Reader]:
    """The registered readers (of ``family``), in the order :func:`sniff` asks them."""
    return sorted((r for r in _READERS.values() if family is None or r.family == family),
                  key=lambda r: (r.priority, r.name))


def get(name: str, family: str | None = None, file=None) -> Reader:
    """The reader called ``name``; an :class:`InputError` naming the known ones otherwise."""
    r = _READERS.get(name)
    if r is None or (family is not None and r.family != family):
        raise InputError(f"unknown {family or 'reader'} format", file=file,
                         expected=", ".join(m.name for m in members(family)), got=name)
    return r


def signatures(family: str) -> list[str]:
    return [r.signature for r in members(family) if r.sniff is not None]


def native_percentiles(name: str | None) -> str:
    """The native percentile interpolation of format ``name`` (``linear`` when unknown)."""
    r = _READERS.get(name or "")
    return r.percentiles if r is not None else "linear"


def _unknown(path, family: str, why: str) -> InputError:
    return InputError(why, file=path, expected="one of: " + "; ".join(signatures(family)))


def resemblance(sample: Sample, family: str) -> list[tuple[float, Reader, list[str], list[str]]]:
    """Readers of ``family`` whose layout ``sample`` partly matches, best first: (share of marks found,
    reader, marks found, marks missing). Only readers with at least :data:`MIN_MARKS` marks found and at least
    :data:`MIN_MARK_SHARE` of their marks are listed; zip workbooks are not scored (their text is not in the sample)."""
    if sample.is_zip:
        return []
    try:
        text = sample.joined.lower()
    except InputError:
        return []
    out = []
    for r in members(family):
        if not r.marks or r.binary:
            continue
        found = [m for m in r.marks if m.lower() in text]
        if len(found) >= MIN_MARKS and len(found) >= MIN_MARK_SHARE * len(r.marks):
            out.append((len(found) / len(r.marks), r, found, [m for m in r.marks if m not in found]))
    return sorted(out, key=lambda t: (-t[0], t[1].priority))


def layout_label(r: Reader) -> str:
    """How an error names a reader's layout: ``name (signature)``."""
    return f"{r.name} ({r.signature})"


def near_miss(path, sample: Sample, family: str) -> InputError | None:
    """The error for a file that resembles a layout none of whose sniff tests accepted it (None if it resembles
    none): names the layout, the marks missing and, when the reader itself fails on the file, what it found
    malformed and where."""
    best = resemblance(sample, family)
    if not best:
        return None
    score, r, found, missing = best[0]
    head = f"resembles the {layout_label(r)} layout ({len(found)} of {len(r.marks)} marks)"
    detail = None
    try:
        r.read(path)
    except InputError as e:  # the reader's own account: what is malformed, on which row
        detail = e
    except Exception as e:  # noqa: BLE001 - a near-miss may break a reader in any way; report, never trace
        detail = InputError(f"the {r.name} reader fails on it ({type(e).__name__})")
    miss = f"missing {', '.join(repr(m) for m in missing)}" if missing else "its signature test failed"
    if detail is None:
        return InputError(f"{head} but is not one: {miss}", file=path, expected=r.signature)
    return InputError(f"{head} but is not one: {miss}; {detail.message}", file=path, sheet=detail.sheet,
                      row=detail.row, column=detail.column, field=detail.field,
                      expected=detail.expected or r.signature, got=detail.got)


def match(sample: Sample, family: str) -> Reader | None:
    """The first of ``family``'s readers (by priority) whose sniff test accepts ``sample``, or None."""
    for r in members(family):
        if r.sniff is not None and r.binary == sample.is_zip and r.sniff(sample):
            return r
    return None


def sample_of(path, head_bytes: int | None = None) -> Sample:
    """A :class:`Sample` of ``path``: all of it, or only its first ``head_bytes`` (large streamed exports)."""
    if head_bytes is None:
        return Sample(Path(path), T.read_bytes(path))
    with open(T.existing(path), "rb") as fh:
        raw = fh.read(head_bytes + 1)
    return Sample(Path(path), raw[:head_bytes], truncated=len(raw) > head_bytes)


def sniff(path, family: str) -> str:
    """The format name of ``path`` among ``family``'s readers, from its content (never its extension)."""
    sample = sample_of(path)
    if not sample.raw.strip():
        raise InputError("empty file", file=path, expected="an instrument export or sieve table")
    r = match(sample, family)
    if r is None:
        near = near_miss(path, sample, family)
        if near is not None:
            raise near
        raise _unknown(path, family, "unknown workbook layout" if sample.is_zip else "unknown file layout")
    return r.name
