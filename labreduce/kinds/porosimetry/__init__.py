"""The porosimetry experiment kind (registered by :mod:`labreduce.kinds.characterisation`)."""
