"""The cyclone experiment kind."""
from labreduce.kinds.cyclone import kind  # noqa: F401  (registers the kind)
