"""labreduce: from raw particle-attrition lab records to validated numbers, kernels and reports.

``import labreduce`` is cheap: the names below load on first use (module ``__getattr__``, PEP 562), so that
``labreduce --help`` does not import pint, pandas or numba. For notebooks::

    import labreduce
    res = labreduce.reduce("impact", "raw_data/impact")   # the kind's result: .tables(), .figures(), .summary()
    psd = labreduce.read_psd("raw_data/psd/feed_psd.csv")
    ks = labreduce.kernels.load("reports/kernels.json")
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

# name -> "module:attribute" (or "module" for a sub-package), resolved on first access
_LAZY = {
    "InputError": "labreduce.core.errors:InputError",
    "ureg": "labreduce.core.units:ureg",
    "Q_": "labreduce.core.units:Q_",
    "reduce": "labreduce.api:reduce",
    "read_psd": "labreduce.api:read_psd",
    "kinds_available": "labreduce.api:kinds_available",
    "kernels": "labreduce.kernels",
    "pbm": "labreduce.pbm",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    ref = _LAZY.get(name)
    if ref is None:
        raise AttributeError(f"module 'labreduce' has no attribute '{name}'")
    module, _, attr = ref.partition(":")
    value = importlib.import_module(module)
    if attr:
        value = getattr(value, attr)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
