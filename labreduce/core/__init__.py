"""The bottom layer, imported by every other: input errors and flags (:mod:`.errors`), units (:mod:`.units`),
atomic file output and JSON (:mod:`.io`), the result base class (:mod:`.result`), replicate statistics
(:mod:`.stats`), the report document model (:mod:`.document`) and the one number format (:mod:`.format`)."""
