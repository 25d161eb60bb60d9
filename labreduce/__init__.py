"""labreduce: from raw particle-attrition lab records to validated numbers, kernels and reports."""

__version__ = "0.1.0"

from labreduce.core.errors import InputError  # noqa: E402
from labreduce.core.units import ureg, Q_  # noqa: E402

__all__ = ["__version__", "InputError", "ureg", "Q_"]
