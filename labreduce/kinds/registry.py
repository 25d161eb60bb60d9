"""Registry of experiment kinds (MultiQC-style: each kind registers itself; ``labreduce run`` asks them all).

A kind is a folder name in a campaign (``impact/``, ``cyclone/``, ``jet/``, ...), a data-entry schema, and a
function that reduces a workbook or folder into a :class:`~labreduce.core.result.ReductionResult`. The kind packages
of this package (``impact/``, ``indentation/``, ...) register on import; :func:`discover` imports them all.

Registration is cheap: a kind's ``__init__.py`` gives its name, title, folder and help text, and *references* --
``"module:attribute"`` strings -- to its ``reduce`` function, its schema, its command-line options and its settings.
A reference is imported on first use (:func:`labreduce.core.lazy.resolve`), so ``labreduce --help`` does not
import numpy, scipy or numba, and ``labreduce reduce impact`` imports the impact kind only. A kind's references
point into its own package (``tests/test_registry_lazy.py``); a callable or an object may be given instead.
"""
from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from typing import Any, Callable

from labreduce.core.errors import InputError
from labreduce.core.names import did_you_mean
from labreduce.core.lazy import forward_attributes, is_reference, resolve  # noqa: F401 (the kinds' helpers)


class _Reference:
    """A field of :class:`ExperimentKind` that holds a reference and gives the object it names."""

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        raw = obj._raw[self.name]
        if is_reference(raw):
            raw = obj._raw[self.name] = resolve(raw)
        return raw

    def __set__(self, obj, value):
        obj._raw[self.name] = value


class _Extra(dict):
    """``ExperimentKind.extra``: a dict whose reference values are resolved (and kept) when read."""

    def __getitem__(self, key):
        value = dict.__getitem__(self, key)
        if is_reference(value):
            value = resolve(value)
            dict.__setitem__(self, key, value)
        return value

    def get(self, key, default=None):
        return self[key] if key in self else default

    def values(self):
        return [self[k] for k in self]

    def items(self):
        return [(k, self[k]) for k in self]


class ExperimentKind:
    """One experiment kind.

    Parameters
    ----------
    name : str
        Command and folder name, e.g. ``"impact"``.
    title : str
        Human title, e.g. ``"Single-particle impact tests"``.
    reduce : callable or reference
        ``reduce(path, **settings) -> ReductionResult``.
    schema : WorkbookSchema, reference or None
        The data-entry workbook of ``labreduce template NAME`` (None: the kind has none).
    folder : str, optional
        Campaign sub-folder (default: ``name``).
    order : int
        Position in reports and ``run``.
    add_arguments, settings_from_args : callable or reference, optional
        ``add_arguments(parser)`` adds the options of ``labreduce reduce NAME``; ``settings_from_args(args)`` turns
        them into settings for ``reduce``.
    help : str
        Description of ``labreduce reduce NAME``.
    extra : dict
        ``settings`` (names, a callable giving them, or a reference to either), ``setting_meanings`` (dict or
        reference), ``path_help``, ``measures_materials``.
    """

    reduce = _Reference()
    schema = _Reference()
    add_arguments = _Reference()
    settings_from_args = _Reference()

    def __init__(self, name: str, title: str, reduce: Callable[..., Any] | str | None = None, schema: Any = None,
                 folder: str | None = None, order: int = 50, add_arguments: Callable | str | None = None,
                 settings_from_args: Callable | str | None = None, help: str = "", extra: dict | None = None):
        self._raw: dict[str, Any] = {}
        self.name, self.title, self.folder, self.order, self.help = name, title, folder, order, help
        self.reduce, self.schema = reduce, schema
        self.add_arguments, self.settings_from_args = add_arguments, settings_from_args
        self.extra = _Extra(extra or {})

    def __repr__(self) -> str:
        return f"ExperimentKind(name={self.name!r}, folder={self.dirname!r}, order={self.order})"

    @property
    def dirname(self) -> str:
        return self.folder or self.name

    @property
    def has_schema(self) -> bool:
        """Whether the kind has a data-entry workbook (known without importing it)."""
        return self._raw["schema"] is not None

    def references(self) -> dict[str, str]:
        """The references not yet resolved, by field (``extra`` ones as ``extra.KEY``)."""
        refs = {k: v for k, v in self._raw.items() if is_reference(v)}
        refs.update({f"extra.{k}": v for k, v in dict.items(self.extra) if is_reference(v)})
        return refs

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
    """Import every kind package of this package once, so each registers its kind; return the registry in order.

    A kind package's ``__init__`` holds only its registration (references, not implementations), so this is cheap.
    """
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
            hint = did_you_mean(key, everyone)
            raise InputError("unknown setting: no experiment kind uses it", field=key,
                             expected=(hint + " " if hint else "") + "one of " + ", ".join(sorted(everyone)))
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
