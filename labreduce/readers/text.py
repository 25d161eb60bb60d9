"""Shared text handling for instrument exports: encoding detection, line splitting, delimiter and decimal-comma
sniffing, number parsing, unit suffixes inside cells. Every failure is an :class:`InputError` naming the file
and what was expected."""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path

from labreduce.core.errors import Flag, InputError

ZIP_MAGIC = b"PK\x03\x04"


def existing(path) -> Path:
    """``path`` as a Path, or an InputError when it is not a file."""
    p = Path(path)
    if not p.is_file():
        raise InputError("file not found", file=p, expected="an existing file")
    return p


#: an instrument text export (a PSD table, an indentation curve) is kilobytes to a few MB; a larger file is not
#: one, and reading it whole would hold it (and its decoded text and rows) in memory several times over
MAX_EXPORT_BYTES = 64 * 1024 * 1024


def read_bytes(path) -> bytes:
    p = existing(path)
    size = p.stat().st_size
    if size > MAX_EXPORT_BYTES:
        raise InputError(f"file of {size / 1e6:.0f} MB is too large for an instrument export; refused unread",
                         file=p, expected=f"at most {MAX_EXPORT_BYTES / 1e6:.0f} MB")
    return p.read_bytes()


def decode(raw: bytes, file=None) -> tuple[str, str]:
    """Decode bytes: BOM-marked UTF-16/UTF-8 first, BOM-less UTF-16 by its NUL pattern, then UTF-8, then cp1252.

    Returns (text, encoding name). A UTF-16 file cut in the middle of a character or holding unpaired
    surrogates is an InputError (damaged), not a silent replacement.
    """
    if raw.startswith(ZIP_MAGIC):
        raise InputError("binary (zip/xlsx) content where text was expected", file=file,
                         expected="a text export")
    try:
        if raw.startswith(b"\xff\xfe") or raw.startswith(b"\xfe\xff"):
            return raw.decode("utf-16"), "utf-16"
        if raw.startswith(b"\xef\xbb\xbf"):
            return raw[3:].decode("utf-8"), "utf-8-sig"
        head = raw[:400]
        if len(head) >= 4 and head[1::2].count(0) > 0.4 * len(head[1::2]) and head[0::2].count(0) == 0:
            return raw.decode("utf-16-le"), "utf-16-le"
        if len(head) >= 4 and head[0::2].count(0) > 0.4 * len(head[0::2]) and head[1::2].count(0) == 0:
            return raw.decode("utf-16-be"), "utf-16-be"
    except UnicodeDecodeError as e:
        raise InputError(f"undecodable {e.encoding} text (truncated or wrong encoding)", file=file,
                         expected="text that decodes completely in the encoding its BOM declares",
                         got=f"byte {e.start}") from None
    if b"\x00" in raw[:2000]:
        raise InputError("binary content (NUL bytes) in a text export", file=file,
                         expected="text in UTF-8, UTF-16 (with BOM) or cp1252")
    try:
        return raw.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        return raw.decode("cp1252", errors="strict" if _cp1252_ok(raw) else "replace"), "cp1252"


def drop_stray_nul(raw: bytes) -> bytes:
    """``raw`` without NUL bytes at its end when the rest holds none (some exporters, e.g. Horiba's, end the
    file with a stray NUL); UTF-16 text (NUL in every other byte) is left alone."""
    body = raw.rstrip(b"\x00")
    return body if len(body) < len(raw) and b"\x00" not in body else raw


def decode_export(raw: bytes, path, *, binary: str, expected: str, cp1252_errors: str = "strict") -> str:
    """Decode a data-entry CSV or an instrument text export: BOM-marked UTF-16/UTF-8, then UTF-8, then cp1252.

    NUL bytes in the first 4 kB of a file that is not UTF-8 mean binary content (or BOM-less UTF-16): an
    :class:`InputError` with message ``binary`` and ``expected``. ``cp1252_errors`` is the codec's error mode.
    """
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        return raw.decode("utf-16")
    if raw.startswith(b"\xef\xbb\xbf"):
        return raw[3:].decode("utf-8")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        pass
    if b"\x00" in raw[:4096]:
        raise InputError(binary, file=path, expected=expected)
    return raw.decode("cp1252", errors=cp1252_errors)


_VALUE_UNIT = re.compile(r"^\s*(?P<value>[^()\s]+)\s*\((?P<unit>[^()]*)\)\s*$")


def value_and_unit(cell) -> tuple[str, str | None]:
    """Split a cell like ``207.05548(µm)`` or `` 85.9(%)`` into (``207.05548``, ``µm``); (cell, None) if no unit."""
    s = str(cell if cell is not None else "").strip().strip('"').strip()
    m = _VALUE_UNIT.match(s)
    return (m.group("value"), m.group("unit").strip()) if m else (s, None)


def _cp1252_ok(raw: bytes) -> bool:
    try:
        raw.decode("cp1252")
        return True
    except UnicodeDecodeError:
        return False


def read_text(path) -> tuple[str, str]:
    raw = read_bytes(path)
    return decode(raw, file=path)


def read_table(path, *, stray_nul: bool = False) -> tuple[list[list[str]], str, str, str]:
    """(rows of cells, encoding, delimiter, decimal mark) of a delimited text export.

    ``stray_nul``: ignore NUL bytes at the end of the file (see :func:`drop_stray_nul`).
    """
    raw = read_bytes(path)
    text, enc = decode(drop_stray_nul(raw) if stray_nul else raw, file=path)
    lines = split_lines(text)
    delim = sniff_delimiter(lines)
    rows = split_rows(lines, delim)
    return rows, enc, delim, guess_decimal(rows, delim)


def header_row(rows: list[list[str]], *, file, expected: str) -> int:
    """Index of the first non-blank row (the header); an empty file is an InputError."""
    i = next((i for i, r in enumerate(rows) if any(c.strip() for c in r)), None)
    if i is None:
        raise InputError("empty file", file=file, expected=expected)
    return i


def data_rows(rows: list[list[str]], width: int, *, file, start: int = 2):
    """(row number a person sees, cells) of the non-blank rows, from row ``start`` (1-based); a row with fewer
    than ``width`` cells is a truncated file."""
    for i, r in enumerate(rows, start=start):
        if not any(c.strip() for c in r):
            continue
        if len(r) < width:
            raise InputError("short row (truncated file?)", file=file, row=i, expected=f"{width} cells", got=len(r))
        yield i, r


def split_lines(text: str) -> list[str]:
    """Split on CRLF, LF or bare CR (Multisizer 3 writes old-Mac CR line ends)."""
    return re.split(r"\r\n|\n|\r", text)


def sniff_delimiter(lines: list[str]) -> str:
    """Tab, semicolon or comma, whichever splits the first non-empty lines most consistently."""
    sample = [ln for ln in lines[:60] if ln.strip()]
    best, score = ",", -1.0
    for d in ("\t", ";", ","):
        counts = [ln.count(d) for ln in sample]
        if not counts or max(counts) == 0:
            continue
        # favour delimiters present on most lines
        s = sum(1 for c in counts if c > 0) + 0.001 * max(counts)
        if s > score:
            best, score = d, s
    return best


def split_rows(lines: list[str], delimiter: str) -> list[list[str]]:
    """Split lines into cells honouring double quotes (a quoted field may hold the delimiter)."""
    out = []
    for row in csv.reader(io.StringIO("\n".join(lines)), delimiter=delimiter, quotechar='"'):
        out.append([c.strip() for c in row])
    # csv.reader drops nothing but a trailing empty line; keep row count aligned with lines
    while len(out) < len(lines):
        out.append([])
    return out


_NUM = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")
_NUM_COMMA = re.compile(r"^[+-]?(\d+(,\d*)?|,\d+)([eE][+-]?\d+)?$")


def parse_number(cell, decimal: str = ".") -> float | None:
    """A float from a cell, or None for a blank. Accepts decimal comma when ``decimal == ','``.

    Raises ValueError for non-numeric text (callers turn it into a located InputError).
    """
    if cell is None:
        return None
    if isinstance(cell, (int, float)) and not isinstance(cell, bool):
        return float(cell)
    s = str(cell).strip().replace("\u00a0", "")
    if s == "":
        return None
    if decimal == "," and _NUM_COMMA.match(s):
        return float(s.replace(",", "."))
    if _NUM.match(s):
        return float(s)
    low = s.lower()
    if low in ("nan", "-nan", "n/a", "na"):
        return float("nan")
    raise ValueError(s)


def is_number(cell, decimal: str = ".") -> bool:
    try:
        return parse_number(cell, decimal) is not None
    except ValueError:
        return False


def guess_decimal(rows: list[list[str]], delimiter: str) -> str:
    """Decimal comma when the delimiter is not a comma and numbers like ``12,5`` occur but ``12.5`` do not."""
    if delimiter == ",":
        return "."
    comma = dot = 0
    for r in rows[:400]:
        for c in r:
            if _NUM_COMMA.match(c) and "," in c:
                comma += 1
            elif _NUM.match(c) and "." in c:
                dot += 1
    return "," if comma > dot else "."


def number(cell, *, file, row=None, column=None, decimal=".", what="a number") -> float:
    """Parse a required number, raising a located InputError."""
    try:
        v = parse_number(cell, decimal)
    except ValueError:
        raise InputError(f"not a number", file=file, row=row, column=column, expected=what, got=cell) from None
    if v is None:
        raise InputError("blank cell", file=file, row=row, column=column, expected=what)
    return v


def optional_number(cell, decimal=".") -> float | None:
    try:
        return parse_number(cell, decimal)
    except ValueError:
        return None


def norm_header(s) -> str:
    """Lower-case header with whitespace collapsed (for header matching)."""
    return re.sub(r"\s+", " ", str(s if s is not None else "")).strip().lower()


PERCENT_SUM_ERROR = 5.0   # % points: a distribution in % summing outside 100 ± this is rejected
PERCENT_SUM_FLAG = 0.5    # % points: outside 100 ± this it is accepted, renormalised and flagged


def check_percent_sum(values, *, file, where: str, flags: list, row=None, column=None) -> float:
    """Check that class percentages sum to about 100; returns the sum. Far off -> InputError; a little off ->
    a Flag (the fractions are renormalised by the caller)."""
    s = float(sum(values))
    if abs(s - 100.0) > PERCENT_SUM_ERROR:
        raise InputError(f"{where}: class percentages sum to {s:.4g} %", file=file, row=row, column=column,
                         expected=f"a sum of 100 % (± {PERCENT_SUM_ERROR:g})", got=round(s, 6))
    if abs(s - 100.0) > PERCENT_SUM_FLAG:
        flags.append(Flag("renormalised", where, f"class percentages sum to {s:.4g} %; renormalised to 100 %"))
    return s


def check_nonnegative(values, sizes, *, file, where: str, row0=None, column=None):
    for k, v in enumerate(values):
        if v < 0:
            raise InputError(f"{where}: negative fraction at {sizes[k]:g} µm", file=file,
                             row=None if row0 is None else row0 + k, column=column, expected="fractions >= 0",
                             got=v)
