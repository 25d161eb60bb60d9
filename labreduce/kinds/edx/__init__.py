"""The edx experiment kind (registered by :mod:`labreduce.kinds.characterisation`)."""
