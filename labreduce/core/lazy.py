"""References resolved on first use: the registry pattern that keeps ``import labreduce`` and ``labreduce --help``
cheap.

A reference is a ``"package.module:attribute"`` string; :func:`resolve` imports the module with
:func:`importlib.import_module` when the object is first needed. Registries (experiment kinds, CLI commands) hold
references instead of objects, so that listing them imports nothing heavy. A reference must point down the
layers, as an import would (``tests/test_registry_lazy.py`` checks every one in the package): it is an import
that happens later, not a way round the layer rules.
"""
from __future__ import annotations

import importlib
from typing import Any, Callable


def is_reference(value) -> bool:
    """True for a ``"labreduce.module:attribute"`` string."""
    return isinstance(value, str) and value.count(":") == 1 and value.startswith("labreduce.")


def resolve(ref):
    """The object a ``"module:attribute"`` reference names (its module imported on use), or ``ref`` itself when
    it is not a reference."""
    if not is_reference(ref):
        return ref
    module, attr = ref.split(":")
    return getattr(importlib.import_module(module), attr)


class LazyModule:
    """A module imported on first attribute access: ``K = LazyModule("labreduce.kernels")``, then ``K.load(p)``."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr: str) -> Any:
        return getattr(importlib.import_module(self._name), attr)

    def __repr__(self) -> str:
        return f"LazyModule({self._name!r})"


def forward_attributes(module: str, names) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) that looks ``names`` up in ``module`` on first use (a package whose
    ``__init__`` stays cheap while ``from package import name`` still works)."""
    names = frozenset(names)

    def __getattr__(name: str):
        if name not in names:
            raise AttributeError(f"module '{module.rsplit('.', 1)[0]}' has no attribute '{name}'")
        return getattr(importlib.import_module(module), name)
    return __getattr__
