"""The one error type for bad input, and the flag type for accepted-but-noted input.

Every reader and reduction raises :class:`InputError` for input it cannot trust. The CLI prints it as one line
(no traceback) and exits with code 2.
"""
from __future__ import annotations

from dataclasses import dataclass, field, asdict
from pathlib import Path
from typing import Any


class InputError(ValueError):
    """Bad input, located as precisely as the reader knows.

    Parameters
    ----------
    message : str
        What is wrong.
    file, sheet, row, column : optional
        Where. ``row`` is the row number a person sees (spreadsheet row, 1-based, header row included; for CSV
        the 1-based line number). ``column`` is the header name (or letter where there is no header).
    expected : str, optional
        What the reader expected there.
    got : optional
        What it found.
    """

    def __init__(self, message: str, *, file: str | Path | None = None, sheet: str | None = None,
                 row: int | None = None, column: str | None = None, expected: str | None = None,
                 got: Any = None, field: str | None = None):
        self.message = message
        self.file = str(file) if file is not None else None
        self.sheet, self.row, self.column, self.field = sheet, row, column, field  # where
        self.expected, self.got = expected, got  # what
        super().__init__(self.__str__())

    def located(self, **where) -> "InputError":
        """Return a copy with missing location parts filled in (callers higher up know the file)."""
        kw = dict(file=self.file, sheet=self.sheet, row=self.row, column=self.column, field=self.field)
        for k, v in where.items():
            if kw.get(k) is None and v is not None:
                kw[k] = v
        return InputError(self.message, expected=self.expected, got=self.got, **kw)

    def where(self) -> str:
        parts = []
        if self.file:
            parts.append(f"file {self.file}")
        if self.sheet:
            parts.append(f"sheet '{self.sheet}'")
        if self.row is not None:
            parts.append(f"row {self.row}")
        if self.column:
            parts.append(f"column '{self.column}'")
        if self.field:
            parts.append(f"field '{self.field}'")
        return ", ".join(parts)

    def __str__(self) -> str:
        s = self.message
        if self.expected:
            s += f"; expected {self.expected}"
        if self.got is not None:
            got = self.got.item() if hasattr(self.got, "item") and hasattr(self.got, "dtype") else self.got
            g = repr(got)
            s += f", got {g[:80]}"
        w = self.where()
        return f"{w}: {s}" if w else s

    def to_dict(self) -> dict:
        return {"error": "input", "message": self.message, "file": self.file, "sheet": self.sheet,
                "row": self.row, "column": self.column, "field": self.field, "expected": self.expected,
                "got": None if self.got is None else str(self.got)}


@dataclass
class Flag:
    """A note attached to a result: a warning, an exclusion, or a method-validity flag.

    ``kind`` is a short machine word (``"excluded"``, ``"fragmentation"``, ``"warning"``, ...); ``where`` names
    the record (run id, row, segment); ``message`` says what and why.
    """

    kind: str
    where: str
    message: str
    level: str = "warning"
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)

    def __str__(self) -> str:
        return f"[{self.kind}] {self.where}: {self.message}"
