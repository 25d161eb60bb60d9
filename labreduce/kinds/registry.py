"""Registry of experiment kinds (MultiQC-style: each kind registers itself; ``labreduce run`` asks them all).

A kind is a folder name in a campaign (``impact/``, ``cyclone/``, ``jet/``, ...), a data-entry schema, and a
function that reduces a workbook or folder into a :class:`~labreduce.core.result.ReductionResult`. The kind packages
of this package (``impact/``, ``indentation/``, ...) register on import; :func:`discover` imports them all.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from labreduce.core.errors import InputError


@dataclass
class ExperimentKind:
    name: str  # command and folder name, e.g. "impact"
    title: str  # human title, e.g. "Single-particle impact tests"
    reduce: Callable[..., Any]  # reduce(path, **settings) -> ReductionResult
    schema: Any = None  # WorkbookSchema for `labreduce template NAME`
    folder: str | None = None  # campaign sub-folder (default: name)
    order: int = 50  # position in reports and `run`
    add_arguments: Callable | None = None  # add_arguments(argparse parser) for `reduce NAME`
    settings_from_args: Callable | None = None  # (args) -> dict of settings for reduce()
    help: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def dirname(self) -> str:
        return self.folder or self.name

    def known_settings(self) -> set[str] | None:
        """The setting names ``reduce`` understands: ``extra["settings"]`` (names, or a callable giving them), else
        the keys of ``extra["setting_meanings"]``; None when the kind does not say."""
        s = self.extra.get("settings")
        if s is not None:
            return set(s() if callable(s) else s)
        m = self.extra.get("setting_meanings")
        return set(m) if m else None


_PACKAGE = __name__.rsplit(".", 1)[0]
_REGISTRY: dict[str, ExperimentKind] = {}
_discovered = False


def register(kind: ExperimentKind) -> ExperimentKind:
    _REGISTRY[kind.name] = kind
    return kind


def discover() -> dict[str, ExperimentKind]:
    """Import every kind package of this package once, so each registers its kind; return the registry in order."""
    global _discovered
    if not _discovered:
        package = importlib.import_module(_PACKAGE)  # the kinds package itself (already imported: our parent)
        for m in pkgutil.iter_modules(package.__path__):
            if m.ispkg:  # one package per kind; modules beside them (registry, shared helpers) register none
                importlib.import_module(f"{_PACKAGE}.{m.name}")
        _discovered = True
    return dict(sorted(_REGISTRY.items(), key=lambda kv: (kv[1].order, kv[0])))


def get(name: str) -> ExperimentKind:
    reg = discover()
    if name not in reg:
        raise KeyError(f"unknown experiment kind '{name}'; known: {', '.join(reg)}")
    return reg[name]


def route_settings(settings: dict) -> Callable[[ExperimentKind], dict]:
    """Campaign-wide settings (``labreduce run --set``): each kind gets only the settings it knows, so that a
    setting of one kind (``model_selection``, ``fit_weighting``) does not trip another that refuses unknown
    names. A setting that no registered kind knows is refused (InputError naming it), not silently dropped."""
    known = {name: k.known_settings() for name, k in discover().items()}
    if all(v is not None for v in known.values()):
        everyone = set().union(*known.values())
        for key in sorted(set(settings) - everyone):
            raise InputError("unknown setting: no experiment kind uses it", field=key,
                             expected="one of " + ", ".join(sorted(everyone)))
    return lambda kind: {k: v for k, v in settings.items()
                         if known.get(kind.name) is None or k in known[kind.name]}


def find_in_campaign(campaign: Path) -> list[tuple[ExperimentKind, Path]]:
    """The kinds whose folder exists in ``campaign``, in report order."""
    out = []
    for k in discover().values():
        d = Path(campaign) / k.dirname
        if d.is_dir():
            out.append((k, d))
    return out
