"""Campaign-level steps run by ``labreduce run`` after every kind is reduced, each a module of this package that
registers itself.

A hook is ``fn(campaign, out, results, report=True) -> dict | None``; what it returns is merged into the
campaign's ``summary.json`` (in hook order). Hooks run in ascending ``order`` (ties: module name): the materials
registry (10), the kernel export (20), hooks that read ``kernels.json`` (default 50), the campaign summary PDF
(90, which lists the kernels and every flag). :func:`all_hooks` imports every module here once.
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable

DEFAULT_ORDER = 50
_HOOKS: dict[Callable, int] = {}
_discovered = False


def register(fn: Callable | None = None, *, order: int = DEFAULT_ORDER):
    """Register ``fn`` as a campaign hook running at ``order``; usable as ``@register`` or
    ``@register(order=20)``."""
    def add(f: Callable) -> Callable:
        _HOOKS.setdefault(f, order)
        return f
    return add if fn is None else add(fn)


def all_hooks() -> list[Callable]:
    """Every registered hook, in run order (importing this package's modules on the first call)."""
    global _discovered
    if not _discovered:
        for m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
            importlib.import_module(f"{__name__}.{m.name}")
        _discovered = True
    return [f for f, _ in sorted(_HOOKS.items(), key=lambda kv: (kv[1], kv[0].__module__, kv[0].__name__))]
