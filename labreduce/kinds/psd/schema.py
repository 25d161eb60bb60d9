"""Reading of the psd kind: every PSD export under a folder, format sniffed from the content
(:func:`labreduce.readers.psd.read_psd`; docs/psd.md lists the instruments)."""
from __future__ import annotations

from pathlib import Path

from labreduce.core.errors import Flag, InputError
from labreduce.readers.psd import read_psd


def psd_files(folder: Path) -> list[Path]:
    """The PSD exports under ``folder`` (or the file itself), sorted; hidden, lock and readme files left out."""
    folder = Path(folder)
    if folder.is_file():
        return [folder]
    return sorted(p for p in folder.rglob("*") if p.is_file() and not p.name.startswith((".", "~$"))
                  and not p.name.lower().startswith("readme"))


def read_campaign_folder(path: Path) -> list[tuple[Path, object]]:
    """``[(file, PSDData), ...]`` for every export under ``path``; InputError when there is none."""
    files = psd_files(path)
    if not files:
        raise InputError("no PSD export found", file=path, expected="instrument exports or sieve tables")
    return [(f, read_psd(f)) for f in files]


def reader_flags(file: Path, data) -> list[Flag]:
    """The reader's flags of one file, named by the file."""
    out = []
    for fl in data.flags:
        rf = {"file": str(file), **fl.to_dict()}
        out.append(Flag(rf.get("kind", "reader"), f"{Path(rf['file']).name}: {rf.get('where', '')}",
                        rf.get("message", ""), level=rf.get("level", "warning")))
    return out
