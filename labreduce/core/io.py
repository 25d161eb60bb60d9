"""Safe file output and provenance helpers.

Outputs are written to a temporary file in the destination folder and renamed into place, so a run killed
mid-way leaves no partial file. Nothing here ever writes next to an input.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import tempfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np


def sha256(path: str | Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


PARTIAL_TAG = "labreduce-partial-"


def remove_partials(folder: str | Path) -> list[Path]:
    """Delete temporary files a killed run left behind in ``folder`` (never a finished output)."""
    folder = Path(folder)
    gone = []
    if folder.is_dir():
        for p in folder.rglob(f".*{PARTIAL_TAG}*"):
            if p.is_file():
                p.unlink()
                gone.append(p)
    return gone


@contextlib.contextmanager
def atomic_path(dest: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``dest``; on success rename it onto ``dest`` (atomic on POSIX)."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.{PARTIAL_TAG}", suffix=suffix or dest.suffix or ".tmp",
                               dir=dest.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs are ordinary files
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(dest: str | Path, text: str) -> Path:
    with atomic_path(dest) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(dest)


def write_bytes(dest: str | Path, data: bytes) -> Path:
    with atomic_path(dest) as tmp:
        tmp.write_bytes(data)
    return Path(dest)


def _json_default(o: Any):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "to_dict"):
        return o.to_dict()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def clean_json(obj: Any) -> Any:
    """Replace NaN/inf by None recursively so the JSON is standard (RFC 8259)."""
    if isinstance(obj, dict):
        return {str(k): clean_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean_json(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if np.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return clean_json(obj.tolist())
    return obj


def dumps_json(obj: Any) -> str:
    return json.dumps(clean_json(obj), indent=2, default=_json_default, allow_nan=False, sort_keys=False)


def write_json(dest: str | Path, obj: Any) -> Path:
    return write_text(dest, dumps_json(obj) + "\n")


def write_csv(dest: str | Path, df) -> Path:
    with atomic_path(dest) as tmp:
        df.to_csv(tmp, index=False, lineterminator="\n", float_format="%.10g")
    return Path(dest)


FIGURE_DPI = 150


def figure_png(fig, dpi: int = FIGURE_DPI) -> bytes:
    """The figure drawn once as PNG bytes (fixed metadata, ``bbox_inches="tight"``), kept on the figure: the PNG
    file of ``labreduce run`` and the PDF report show the same pixels, and a figure is never drawn twice."""
    cached = getattr(fig, "_labreduce_png", None)
    if cached is not None and cached[0] == dpi:
        return cached[1]
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, dpi=dpi, bbox_inches="tight")
    data = buf.getvalue()
    fig._labreduce_png = (dpi, data)
    return data


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height in pixels of PNG bytes (the IHDR chunk)."""
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def save_figure(fig, dest: str | Path) -> Path:
    """Save a matplotlib figure atomically with fixed metadata (reruns give identical bytes); PNG through
    :func:`figure_png`, so a figure also shown in a report is drawn once."""
    dest = Path(dest)
    fmt = dest.suffix.lstrip(".") or "png"
    if fmt == "png":
        return write_bytes(dest, figure_png(fig))
    meta = {"pdf": {"Creator": None, "Producer": None, "CreationDate": None},
            "svg": {"Date": None, "Creator": None}}.get(fmt, {})
    with atomic_path(dest) as tmp:
        fig.savefig(tmp, format=fmt, metadata=meta, dpi=FIGURE_DPI, bbox_inches="tight")
    return dest


_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_name(text: str, default: str = "item") -> str:
    """Turn a sample or run name from a file into a safe file-name component (no path traversal)."""
    s = _SAFE.sub("_", str(text)).strip("._")
    return s[:80] or default
