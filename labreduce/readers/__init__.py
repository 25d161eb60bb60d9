"""Readers: data-entry workbooks (``workbook``) and instrument exports (``psd``, ``indentation``, ``dem``).

Every instrument reader registers itself in :mod:`labreduce.readers.registry`. Importing this package imports
every reader module (modules whose name starts with ``_`` excepted), so the registry is complete whichever
reader a caller imports first: a new reader is its module and its test, with no list to keep in step.
"""
import importlib
import pkgutil

for _member in pkgutil.walk_packages(__path__, __name__ + "."):
    if not _member.name.rsplit(".", 1)[-1].startswith("_"):
        importlib.import_module(_member.name)  # registers the module's readers
