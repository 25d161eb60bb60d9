"""The indentation experiment kind (registered by :mod:`labreduce.kinds.characterisation`)."""
