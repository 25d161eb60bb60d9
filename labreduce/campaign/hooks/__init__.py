"""Campaign-level steps run by ``labreduce run`` after every kind is reduced (each module registers one)."""
