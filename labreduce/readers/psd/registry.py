"""Pick the reader of a PSD file by its content (not its extension).

:func:`sniff` returns the format name; :func:`read_psd` reads with the matching reader. A file matching no
signature is an :class:`InputError` listing what was looked for.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from labreduce.core.errors import InputError
from labreduce.readers.psd import _text as T
from labreduce.readers.psd.beckman import read_ls_report, read_ls_run, read_ls_xlsx, read_multisizer
from labreduce.readers.psd.camsizer import read_camsizer_xle
from labreduce.readers.psd.malvern import (read_mastersizer_csv, read_mastersizer_result_table,
                                           read_mastersizer_size_classes, read_mastersizer_xlsx, read_xlsx_rows)
from labreduce.readers.psd.plain import read_gs_package_results, read_tidy_csv, read_two_column_csv
from labreduce.readers.psd.sieve import read_sieve_csv
from labreduce.psd.distribution import PSDData

READERS: dict[str, Callable[[str | Path], PSDData]] = {
    "mastersizer_csv": read_mastersizer_csv,
    "mastersizer_xlsx": read_mastersizer_xlsx,
    "mastersizer_result_table": read_mastersizer_result_table,
    "mastersizer_size_classes": read_mastersizer_size_classes,
    "ls_run": read_ls_run,
    "ls_report": read_ls_report,
    "ls_xlsx": read_ls_xlsx,
    "multisizer": read_multisizer,
    "camsizer_xle": read_camsizer_xle,
    "tidy_csv": read_tidy_csv,
    "sieve": read_sieve_csv,
    "two_column_csv": read_two_column_csv,
    "gs_package_results": read_gs_package_results,
}

SIGNATURES = [
    "xlsx with 'LS' in A1 (Beckman LS .$av)",
    "xlsx/csv with a 'Result Between User Sizes' header (Malvern Mastersizer)",
    "'[common]' + 'Program=Beckman Coulter LS' (LS .$ls run file)",
    "first line 'LS<TAB>...' (LS text report)",
    "first cell 'Multisizer ...' (Multisizer 3 #M3.CSV)",
    "'Record Number' + 'Dx (50)' header (Mastersizer 3000 result table)",
    "'p3 [%]' + 'Q3 [%]' size table (CAMSIZER X2 .xle)",
    "'Size Classes' + 'Volume Density' header (Mastersizer two-column export)",
    "'size_lo_um, size_hi_um, fraction' header (tidy CSV)",
    "a sieve/mesh/phi/designation column with retained or passing values (sieve analysis)",
    "a two-column size/value header (plain CSV)",
    "'d50, dm_Folk_um, sigma_Folk' header (GS-Package results)",
]


def _unknown(path, why="unknown file layout") -> InputError:
    return InputError(why, file=path, expected="one of: " + "; ".join(SIGNATURES))


def sniff(path) -> str:
    """The format name of ``path`` (a key of :data:`READERS`), from its content."""
    raw = T.read_bytes(path)
    if not raw.strip():
        raise InputError("empty file", file=path, expected="an instrument export or sieve table")
    if raw.startswith(T.ZIP_MAGIC):
        _, rows = read_xlsx_rows(path)
        if rows and rows[0] and str(rows[0][0]).strip() == "LS":
            return "ls_xlsx"
        for r in rows[:5]:
            if any(T.norm_header(c).startswith("result between user sizes") for c in r if c is not None):
                return "mastersizer_xlsx"
        raise _unknown(path, "unknown workbook layout")
    text, _ = T.decode(raw, file=path)
    lines = T.split_lines(text)
    head = [ln for ln in lines[:80]]
    first = head[0].strip() if head else ""
    joined = "\n".join(head)
    if first == "[common]" and "Program=Beckman Coulter LS" in joined:
        return "ls_run"
    if re.match(r"^LS\t", head[0] if head else ""):
        return "ls_report"
    if first.lstrip('"').startswith("Multisizer"):
        return "multisizer"
    if any("result between user sizes" in ln.lower() for ln in head[:3]):
        return "mastersizer_csv"
    low = joined.lower()
    if "record number" in low and re.search(r"dx ?\(\s*50\s*\)", low):
        return "mastersizer_result_table"
    if "p3 [%]" in joined and "Q3 [%]" in joined:
        return "camsizer_xle"
    if "size classes" in low and "density" in low:
        return "mastersizer_size_classes"
    hdr_line = next((ln for ln in head if ln.strip()), "")
    h = T.norm_header(hdr_line)
    if "dm_folk_um" in h and "sigma_folk" in h:
        return "gs_package_results"
    if "size_lo_um" in h and "size_hi_um" in h:
        return "tidy_csv"
    if re.search(r"sieve|mesh|phi|designation|aperture|retained", h):
        return "sieve"
    delim = T.sniff_delimiter(head)
    cells = [c for c in T.split_rows([hdr_line], delim)[0] if c.strip()]
    if len(cells) == 2 and not any(T.is_number(c, ",") or T.is_number(c) for c in cells):
        return "two_column_csv"
    raise _unknown(path)


def read_psd(path, format: str | None = None) -> PSDData:
    """Read any supported PSD file; ``format`` forces a reader (a key of :data:`READERS`)."""
    fmt = format or sniff(path)
    if fmt not in READERS:
        raise InputError("unknown PSD format", file=path, expected=", ".join(READERS), got=fmt)
    try:
        data = READERS[fmt](path)
    except InputError as e:
        raise e.located(file=str(path))
    except (UnicodeDecodeError, IndexError, KeyError, StopIteration) as e:
        # a layout that matched the signature but broke the reader: damaged or shifted
        raise InputError(f"damaged {fmt} file ({type(e).__name__})", file=path,
                         expected=f"the complete {fmt} layout") from None
    data.meta.setdefault("format", fmt)
    return data
