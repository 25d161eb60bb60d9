"""Safe file output and provenance helpers.

Outputs are written to a temporary file in the destination folder and renamed into place, so a run killed
mid-way leaves no partial file. Nothing here ever writes next to an input.
"""
from __future__ import annotations

import contextlib
import contextvars
import errno
import hashlib
import io
import json
import os
import re
import shutil
import socket
import tempfile
import tomllib
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from labreduce.core.errors import InputError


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


#: errors of the place written to, not of the program: reported as bad input (exit 2) naming the file
WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EISDIR, errno.ENOTDIR,
                errno.ENAMETOOLONG, errno.EEXIST}


@contextlib.contextmanager
def atomic_path(dest: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``dest``; on success rename it onto ``dest`` (atomic on POSIX).

    A full disk, a read-only or forbidden folder, a folder where a file is meant: an :class:`InputError` naming
    ``dest`` (and the temporary file is removed), never a traceback."""
    try:
        with _atomic_path(dest, suffix) as tmp:
            yield tmp
    except OSError as e:
        if e.errno not in WRITE_ERRNOS:
            raise
        raise InputError(f"cannot write the output: {e.strerror}", file=dest,
                         expected="a writable folder with free space") from None


@contextlib.contextmanager
def _atomic_path(dest: str | Path, suffix: str | None = None) -> Iterator[Path]:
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


# ----------------------------------------------------------------------- portable paths, spreadsheet-safe cells

_PATH_BASES: contextvars.ContextVar[tuple[tuple[str, str], ...]] = contextvars.ContextVar("path_bases", default=())


@contextlib.contextmanager
def paths_relative_to(campaign: str | Path) -> Iterator[None]:
    """While active, every path string under ``campaign`` written by :func:`write_json` / :func:`write_csv` is
    recorded as ``<campaign folder name>/...`` (the same campaign gives the same files from any folder)."""
    name = Path(os.path.abspath(campaign)).name
    bases = []
    for b in (os.path.abspath(campaign), os.path.realpath(campaign)):
        if b not in (x for x, _ in bases):
            bases.append((b, name))
    token = _PATH_BASES.set(tuple(bases))
    try:
        yield
    finally:
        _PATH_BASES.reset(token)


def portable_path_text(text: str) -> str:
    """``text`` with a leading campaign path made relative (see :func:`paths_relative_to`); else unchanged."""
    for base, name in _PATH_BASES.get():
        if text == base:
            return name
        if text.startswith(base + os.sep):
            return name + "/" + text[len(base) + 1:].replace(os.sep, "/")
    return text


#: OWASP CSV injection: a cell starting with one of these is run as a formula by spreadsheet programs
FORMULA_TRIGGERS = ("=", "+", "-", "@", "\t", "\r")
_PLAIN_NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")


def spreadsheet_safe(value: Any) -> Any:
    """A cell value safe to open in a spreadsheet (OWASP rule): a *string* starting with ``=``, ``+``, ``-``,
    ``@``, tab or CR gets a leading apostrophe, so it is shown as text and never run as a formula. Numbers
    (negative ones too), strings that are plain numbers (``-0.5``) and a lone sign (``-``, the unit of a
    dimensionless column: nothing follows it to run) are left as they are."""
    if (isinstance(value, str) and value.startswith(FORMULA_TRIGGERS) and value not in ("-", "+")
            and not _PLAIN_NUMBER.match(value)):
        return "'" + value
    return value


def safe_table(df):
    """A copy of DataFrame ``df`` for writing: every string cell :func:`spreadsheet_safe`, and campaign paths
    portable (:func:`portable_path_text`). Numeric columns are untouched."""
    out = None
    bases = _PATH_BASES.get()
    for c in df.columns:
        col = df[c]
        if col.dtype.kind in "biufcmM":  # numbers, booleans and dates are never neutralised
            continue
        new = col.map(lambda v: spreadsheet_safe(portable_path_text(v) if bases else v)
                      if isinstance(v, str) else v)
        if not new.equals(col):
            if out is None:
                out = df.copy()
            out[c] = new
    if any(isinstance(c, str) and spreadsheet_safe(c) != c for c in df.columns):
        out = (df if out is None else out).rename(columns=lambda c: spreadsheet_safe(c) if isinstance(c, str)
                                                  else c)
    return df if out is None else out


def clean_json(obj: Any) -> Any:
    """Replace NaN/inf by None recursively so the JSON is standard (RFC 8259); campaign paths portable."""
    if isinstance(obj, str):
        return portable_path_text(obj) if _PATH_BASES.get() else obj
    if isinstance(obj, Path):
        return portable_path_text(str(obj)) if _PATH_BASES.get() else str(obj)
    if isinstance(obj, dict):
        return {clean_json(str(k)): clean_json(v) for k, v in obj.items()}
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
    with atomic_path(dest) as tmp:  # string cells neutralised against formula injection (spreadsheet_safe)
        safe_table(df).to_csv(tmp, index=False, lineterminator="\n", float_format="%.10g")
    return Path(dest)


FIGURE_DPI = 150


def figure_png(fig, dpi: int = FIGURE_DPI) -> bytes:
    """The figure drawn once as PNG bytes (fixed metadata, ``bbox_inches="tight"``), kept on the figure: the PNG
    file of ``labreduce run`` and the PDF report show the same pixels, and a figure is never drawn twice."""
    cached = getattr(fig, "_labreduce_png", None)
    if cached is not None and cached[0] == dpi:
        return cached[1]
    buf = io.BytesIO()
    savefig_text_safe(fig, buf, format="png", metadata={"Software": None}, dpi=dpi, bbox_inches="tight")
    data = buf.getvalue()
    fig._labreduce_png = (dpi, data)
    return data


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height in pixels of PNG bytes (the IHDR chunk)."""
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def savefig_text_safe(fig, target, **kw) -> None:
    """``fig.savefig(target, **kw)``; when a name from an input file breaks matplotlib's math text (``'$x^{2$'``,
    a material called ``$5 batch$``), draw again with every text shown as typed instead of failing."""
    try:
        fig.savefig(target, **kw)
    except ValueError as e:  # mathtext raises ValueError on unparsable '$...$'
        texts = fig.findobj(lambda a: hasattr(a, "set_parse_math"))
        if not any("$" in str(t.get_text()) for t in texts) and "$" not in str(e) and "math" not in str(e).lower():
            raise
        for t in texts:
            t.set_parse_math(False)
        if hasattr(target, "seek"):
            target.seek(0)
            target.truncate()
        fig.savefig(target, **kw)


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
        savefig_text_safe(fig, tmp, format=fmt, metadata=meta, dpi=FIGURE_DPI, bbox_inches="tight")
    return dest


_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_name(text: str, default: str = "item") -> str:
    """Turn a sample or run name from a file into a safe file-name component (no path traversal)."""
    s = _SAFE.sub("_", str(text)).strip("._")
    return s[:80] or default


def unique_safe_names(names) -> dict[str, str]:
    """:func:`safe_name` of each name, made unique: names that only differ in characters a file name cannot
    hold (``a/b`` and ``a_b``), or in case, would overwrite each other, so in a colliding group every name but the
    first (sorted) that is already safe gets a short hash of the original (order-independent: reruns repeat)."""
    names = list(dict.fromkeys(str(n) for n in names))
    safe = {n: safe_name(n) for n in names}
    groups: dict[str, list[str]] = {}
    for n, s in safe.items():
        groups.setdefault(s.lower(), []).append(n)  # case-insensitive file systems collide too
    for members in groups.values():
        if len(members) > 1:
            keep = min((n for n in members if safe[n] == n), default=None)  # one name kept as it is
            for n in members:
                if n != keep:
                    safe[n] = f"{safe[n][:72]}-{hashlib.sha256(n.encode()).hexdigest()[:7]}"
    return safe


def _real(p: str | Path) -> Path:
    """The real path (symlinks of every existing part resolved), without requiring it to exist."""
    return Path(os.path.realpath(Path(p).expanduser()))


def _input_folder(p: str | Path) -> Path:
    r = _real(p)
    return r if r.is_dir() else r.parent


def check_outside_inputs(destinations, inputs, what: str = "output folder",
                         inputs_are: str = "an input folder") -> None:
    """Refuse to write into an input: each destination folder, its real path taken (symlinks resolved), may not
    be an input folder, lie inside one, or hold one (a swap or clean-up of the destination would touch raw data).

    ``inputs`` are files or folders read; a file stands for the folder holding it.
    """
    folders = [_input_folder(i) for i in inputs if i is not None]
    for d in destinations:
        rd = _real(d)
        for f in folders:
            if rd == f or f in rd.parents:
                raise InputError(f"the {what} is inside {inputs_are} ({f}); raw data is never written",
                                 file=d, expected="an output folder outside every input folder")
            if rd in f.parents:
                raise InputError(f"the {what} holds {inputs_are} ({f}); raw data is never written",
                                 file=d, expected="an output folder that holds no input")


# ------------------------------------------------------------------------------------ whole-folder outputs

LOCK_SUFFIX = ".labreduce.lock"
STAGING_TAG = ".labreduce-staging-"
OLD_TAG = ".labreduce-old-"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    return True


def _lock_holder(lock: Path) -> dict:
    try:
        return json.loads(lock.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


@contextlib.contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold ``.<name>.labreduce.lock`` beside ``folder`` (created exclusively; it names pid, host and time).

    A second holder gets an :class:`InputError` naming the first; a lock left by a dead process on this host
    (``kill -9``) is taken over.
    """
    folder = _real(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    lock = folder.parent / f".{folder.name}{LOCK_SUFFIX}"
    me = {"pid": os.getpid(), "host": socket.gethostname(),
          "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    for attempt in (1, 2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            h = _lock_holder(lock)
            stale = h.get("host") == me["host"] and isinstance(h.get("pid"), int) and not _pid_alive(h["pid"])
            if stale and attempt == 1:
                lock.unlink(missing_ok=True)
                continue
            raise InputError("the output folder is in use by another labreduce run", file=folder,
                             expected=f"the other run to finish (or delete {lock} if it is dead)",
                             got=f"pid {h.get('pid', '?')} on host {h.get('host', '?')} since "
                                 f"{h.get('time', '?')}") from None
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(json.dumps(me) + "\n")
        break
    try:
        yield lock
    finally:
        if _lock_holder(lock).get("pid") == me["pid"]:
            lock.unlink(missing_ok=True)


def _remove_tree(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink()
    elif p.exists():
        shutil.rmtree(p)  # never follows a symlink inside the tree


def is_output_folder(folder: Path, marker: str = "summary.json") -> bool:
    """An existing folder a run may write into: absent, a folder (its own files are kept, see
    :func:`staged_folder`), never a file."""
    folder = Path(folder)
    return not folder.exists() or folder.is_dir()


OUTPUTS_LIST = "labreduce_outputs.json"  # the top-level entries a run wrote (a rerun replaces them), by the swap


def previous_outputs(folder: Path, marker: str = "summary.json") -> set[str]:
    """The top-level entries of ``folder`` that an earlier run wrote: those its :data:`OUTPUTS_LIST` names or,
    for a folder written before that list existed, the ``marker`` and every entry named (as the first part of a
    path) anywhere in it. Everything else in the folder is the user's and is kept."""
    listed = Path(folder) / OUTPUTS_LIST
    if listed.is_file():
        try:
            names = json.loads(listed.read_text(encoding="utf-8"))
            if isinstance(names, list) and all(isinstance(n, str) for n in names):
                return {*names, OUTPUTS_LIST}
        except (OSError, ValueError, RecursionError):
            pass
    f = Path(folder) / marker
    if not f.is_file():
        return set()
    try:
        doc = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {marker}
    names, stack = {marker}, [doc]
    present = {p.name for p in Path(folder).iterdir()}
    while stack:
        v = stack.pop()
        if isinstance(v, dict):
            stack.extend(v.values())
            stack.extend(v.keys())
        elif isinstance(v, list):
            stack.extend(v)
        elif isinstance(v, str) and v:
            head = v.replace("\\", "/").split("/", 1)[0]
            if head in present:
                names.add(head)
    return names


@contextlib.contextmanager
def staged_folder(folder: str | Path) -> Iterator[Path]:
    """Yield a fresh staging folder beside ``folder``; on success swap it in for ``folder`` whole.

    A crash, SIGTERM or an error leaves the previous ``folder`` as it was (the staging folder is removed, or,
    after ``kill -9``, cleaned by the next run). Nothing is written through an existing file or link of
    ``folder``: the staging folder is new, and the old tree is removed without following links.
    """
    folder = _real(folder)
    parent = folder.parent
    parent.mkdir(parents=True, exist_ok=True)
    for p in parent.glob(f".{folder.name}{STAGING_TAG}*"):  # leftovers of killed runs
        pid = p.name.rsplit("-", 1)[-1]
        if not (pid.isdigit() and _pid_alive(int(pid))):
            _remove_tree(p)
    olds = sorted(parent.glob(f".{folder.name}{OLD_TAG}*"))
    if olds and not folder.exists():  # killed between the two renames of a swap: put the old outputs back
        os.rename(olds[-1], folder)
    for p in parent.glob(f".{folder.name}{OLD_TAG}*"):
        _remove_tree(p)
    staging = parent / f".{folder.name}{STAGING_TAG}{os.getpid()}"
    _remove_tree(staging)
    staging.mkdir()
    try:
        yield staging
        (staging / OUTPUTS_LIST).write_text(json.dumps(sorted(p.name for p in staging.iterdir())) + "\n",
                                            encoding="utf-8")
        old = parent / f".{folder.name}{OLD_TAG}{os.getpid()}"
        if folder.is_dir() and not folder.is_symlink():
            # what the user keeps in the folder (a README, examples/) moves into the new outputs; an earlier
            # run's outputs do not: the swap leaves this run's outputs only, never a mix of two runs
            ours = previous_outputs(folder)
            produced = {p.name for p in staging.iterdir()}
            foreign = sorted(p.name for p in folder.iterdir() if p.name not in ours)
            clash = [n for n in foreign if n in produced]
            if clash:
                raise InputError("the output folder holds files that are not labreduce outputs where this run "
                                 "writes its own (they would be replaced)", file=folder / clash[0],
                                 expected="a new or empty folder, or the output folder of a previous run")
            moved = []
            try:
                for n in foreign:
                    os.rename(folder / n, staging / n)
                    moved.append(n)
                os.rename(folder, old)
            except BaseException:  # interrupted before the swap: the user's files go back where they were
                for n in moved:
                    os.rename(staging / n, folder / n)
                raise
        elif folder.exists() or folder.is_symlink():
            moved = []
            os.rename(folder, old)
        else:
            moved = []
        try:
            os.rename(staging, folder)
        except BaseException:
            if old.exists() and not folder.exists():
                os.rename(old, folder)
                for n in moved:
                    os.rename(staging / n, folder / n)
            raise
        _remove_tree(old)
    finally:
        if staging.exists():
            _remove_tree(staging)


def campaign_path(p: str | Path, campaign: str | Path) -> str:
    """A path recorded in an output: ``<campaign folder name>/<path inside it>`` for a file of the campaign, so
    the same campaign gives the same outputs from any working folder or absolute path; other paths unchanged."""
    ca = Path(os.path.abspath(campaign))
    for pa, base in ((Path(os.path.abspath(p)), ca), (_real(p), _real(campaign))):
        try:
            return (Path(ca.name) / pa.relative_to(base)).as_posix()
        except ValueError:
            continue
    return str(p)


# --------------------------------------------------------------------------------- bounded parsing of inputs

MAX_INT_DIGITS = 30  # a measured or configured integer has a few digits; 400 of them is not a number of ours


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise ValueError(f"an integer of {len(text.lstrip('-'))} digits")
    return int(text)


def loads_json_input(text: str, file=None, what: str = "JSON file"):
    """``json.loads`` for an input file, with every failure an :class:`InputError` (exit 2): syntax, nesting too
    deep for the parser (``[[[[...`` 200 000 deep), integers of more than :data:`MAX_INT_DIGITS` digits."""
    try:
        return json.loads(text, parse_int=_bounded_int)
    except json.JSONDecodeError as e:
        raise InputError(f"not valid JSON: {e.msg}", file=file, row=e.lineno, expected=f"a {what}") from None
    except RecursionError:
        raise InputError("JSON nested too deep", file=file, expected=f"a {what} (a few levels of objects and "
                         "lists)") from None
    except ValueError as e:
        raise InputError(f"number out of range in JSON ({e})", file=file,
                         expected=f"integers of at most {MAX_INT_DIGITS} digits") from None


def loads_toml_input(text: str, file=None, what: str = "TOML file"):
    """``tomllib.loads`` for an input file: a ``TOMLDecodeError`` is re-raised for the caller to locate; nesting
    too deep for the parser, and integers of more than :data:`MAX_INT_DIGITS` digits, are InputErrors."""
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise InputError("TOML nested too deep", file=file, expected=f"a {what} (a few levels of tables and "
                         "arrays)") from None
    _check_ints(doc, file)
    return doc


def _check_ints(obj, file, depth: int = 0) -> None:
    if isinstance(obj, bool):
        return
    if isinstance(obj, int) and abs(obj) >= 10 ** MAX_INT_DIGITS:
        raise InputError("integer out of range", file=file, expected=f"at most {MAX_INT_DIGITS} digits")
    if isinstance(obj, dict):
        for v in obj.values():
            _check_ints(v, file, depth + 1)
    elif isinstance(obj, list):
        for v in obj:
            _check_ints(v, file, depth + 1)
