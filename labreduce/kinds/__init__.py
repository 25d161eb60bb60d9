"""Experiment kinds: one package per kind (``impact/``, ``cyclone/``, ``jet/`` ...), each registering itself.

:func:`discover` imports every kind package so that each registers its :class:`ExperimentKind`.
"""
from labreduce.kinds.registry import (ExperimentKind, discover, find_in_campaign, get, register,  # noqa: F401
                                      route_settings)

__all__ = ["ExperimentKind", "discover", "find_in_campaign", "get", "register", "route_settings"]
