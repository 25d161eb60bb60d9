"""The impact experiment kind."""
from labreduce.kinds.impact import kind  # noqa: F401  (registers the kind)
