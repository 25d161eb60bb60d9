"""Experiment kinds: one package per kind (``impact/``, ``cyclone/``, ``jet/`` ...), each registering itself.

:func:`discover` imports every kind package so that each registers its :class:`ExperimentKind`; a kind package's
``__init__`` holds only the registration, its implementation loads on first use (see :mod:`.registry`).
"""
from labreduce.kinds.registry import (ExperimentKind, discover, find_in_campaign, get, register,  # noqa: F401
                                      resolve, route_settings)

__all__ = ["ExperimentKind", "discover", "find_in_campaign", "get", "register", "resolve", "route_settings"]
