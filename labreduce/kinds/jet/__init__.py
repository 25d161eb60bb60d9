"""The jet experiment kind."""
from labreduce.kinds.jet import kind  # noqa: F401  (registers the kind)
