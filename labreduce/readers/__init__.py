"""Readers: data-entry workbooks (``workbook``) and instrument exports (``psd``)."""
