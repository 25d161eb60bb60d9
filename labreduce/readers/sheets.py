"""Sheet-level checks of the data-entry reader (issue 18, no silent loss): which workbook sheet is which schema
sheet (near-duplicate names refused, hidden sheets never read in silence), hidden rows, and the streamed reading of
large sheet CSVs (never held whole in memory, stopped at the row limit)."""
from __future__ import annotations

import codecs
import csv
import re
import zipfile
from pathlib import Path
from typing import Any

from labreduce.core.errors import Flag, InputError

class SheetRows(dict):
    """What :func:`xlsx_sheets` returns: ``{title: [(row_number, values), ...]}`` plus, per title, the sheet's
    state (``states``: ``visible``, ``hidden`` or ``veryHidden``) and its hidden row numbers (``hidden_rows``)."""

    def __init__(self):
        super().__init__()
        self.states: dict[str, str] = {}
        self.hidden_rows: dict[str, list[int]] = {}


_ROW_TAG = re.compile(rb"<(?:[A-Za-z_][\w.-]*:)?row\b([^>]*)>")
_ATTR = re.compile(rb"""\b(r|hidden)\s*=\s*["']([^"']*)["']""")


def hidden_rows(z: zipfile.ZipFile, member: str) -> list[int]:
    """Row numbers marked ``hidden`` in a worksheet part, scanned in chunks (read-only openpyxl does not report
    row properties, and a person reading the sheet does not see these rows)."""
    out: list[int] = []
    tail = b""
    try:
        f = z.open(member)
    except KeyError:
        return out
    with f:
        while True:
            chunk = f.read(1 << 20)
            buf = tail + chunk
            last = buf.rfind(b"<")
            scan, tail = (buf, b"") if not chunk else (buf[:last], buf[last:]) if last >= 0 else (buf, b"")
            for m in _ROW_TAG.finditer(scan):
                attrs = dict(_ATTR.findall(m.group(1)))
                if attrs.get(b"hidden", b"").lower() in (b"1", b"true") and attrs.get(b"r", b"").isdigit():
                    out.append(int(attrs[b"r"]))
            if not chunk:
                return out




def stream_encoding(path: Path) -> str:
    """The encoding of a large CSV, judged from its first MiB (BOM, else UTF-8 if the head is valid, else
    cp1252; NUL bytes in a non-UTF-8 head mean binary)."""
    with open(path, "rb") as f:
        head = f.read(1 << 20)
    if head.startswith((b"\xff\xfe", b"\xfe\xff")):
        return "utf-16"
    if head.startswith(b"\xef\xbb\xbf"):
        return "utf-8-sig"
    try:
        codecs.getincrementaldecoder("utf-8")().decode(head, final=False)
        return "utf-8"
    except UnicodeDecodeError:
        pass
    if b"\x00" in head[:4096]:
        raise InputError("binary or UTF-16 text without a byte-order mark", file=path,
                         expected="a text CSV in UTF-8, UTF-16 (with BOM) or cp1252")
    return "cp1252"


def csv_rows_streamed(path: Path, max_rows: int) -> list[tuple[int, list[Any]]]:
    """The rows of a large sheet CSV: never held whole in memory, refused as soon as it passes ``max_rows``."""
    enc = stream_encoding(path)
    rows = []
    with open(path, encoding=enc, newline="") as fh:
        sample = fh.read(8192)
        try:
            delim = csv.Sniffer().sniff(sample, delimiters=",;\t").delimiter
        except csv.Error:
            delim = ","
        fh.seek(0)
        reader = csv.reader(fh, delimiter=delim)
        try:
            for i, rec in enumerate(reader, start=1):
                if i > max_rows:
                    raise InputError(f"more than {max_rows} rows (read stopped there)", file=path,
                                     expected=f"at most {max_rows} rows")
                rows.append((reader.line_num, [c if c.strip() != "" else None for c in rec]))
        except csv.Error as e:
            raise InputError(f"malformed CSV ({e})", file=path, row=reader.line_num,
                             expected="delimited text with balanced quotes") from None
        except UnicodeDecodeError as e:
            raise InputError(f"cannot decode text as {enc} ({e.reason})", file=path, row=reader.line_num + 1,
                             expected="one encoding throughout: UTF-8, UTF-16 with BOM, or cp1252") from None
    return rows


def _sheet_key(title: str) -> str:
    """The name a person reads: case, surrounding and repeated blanks do not count (``'Runs '`` is ``runs``)."""
    return re.sub(r"\s+", " ", str(title)).strip().lower()


def match_sheets(path: Path, sheets: SheetRows, schema: Any, flags: list[Flag]) -> dict[str, str]:
    """Schema sheet name -> workbook sheet title (``schema``: a :class:`~labreduce.readers.workbook.WorkbookSchema`).

    Two sheets whose names differ only in case or blanks (a stale hidden copy ``'runs '`` beside ``runs``) are
    refused naming both: which one holds the data cannot be told. A hidden sheet is never read in silence: one
    the schema needs is refused, any other is ignored with a ``hidden_sheet`` flag. Hidden rows of a read sheet
    are read and flagged (``hidden_rows``).
    """
    wanted = {_sheet_key(s.name): s.name for s in schema.sheets}
    by_key: dict[str, list[str]] = {}
    for title in sheets:
        by_key.setdefault(_sheet_key(title), []).append(title)
    out = {}
    for key, titles in by_key.items():
        hidden = [t for t in titles if sheets.states.get(t, "visible") != "visible"]
        if len(titles) > 1 and key in wanted:
            raise InputError("sheet names differ only in case or blanks: "
                             + " and ".join(f"'{t}'" + (" (hidden)" if t in hidden else "") for t in titles),
                             file=path, sheet=titles[0], expected="each sheet name once (delete or rename the "
                             "stale copy)")
        title = titles[0]
        if key not in wanted:
            if hidden:
                flags.append(Flag("hidden_sheet", f"file {path}, sheet '{title}'", "hidden sheet ignored (not a "
                                  "sheet of the template)", level="info"))
            continue
        if hidden:
            raise InputError(f"sheet '{title}' is hidden ({sheets.states[title]}); a hidden sheet is never read",
                             file=path, sheet=title, expected="the sheet made visible, or deleted")
        rows = sheets.hidden_rows.get(title) or []
        if rows:
            shown = ", ".join(map(str, rows[:10])) + (f" and {len(rows) - 10} more" if len(rows) > 10 else "")
            flags.append(Flag("hidden_rows", f"file {path}, sheet '{title}'", f"hidden rows read: {shown} (a "
                              "person looking at the sheet does not see them)", level="warning"))
        out[wanted[key]] = title
    return out


