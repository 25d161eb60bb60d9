"""The dem experiment kind."""
from labreduce.kinds.dem import kind  # noqa: F401  (registers the kind)
