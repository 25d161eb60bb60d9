"""The psd experiment kind."""
from labreduce.kinds.psd import kind  # noqa: F401  (registers the kind)
