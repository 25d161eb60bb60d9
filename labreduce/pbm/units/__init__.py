"""Flowsheet units of the PBM (thesis §6.2, Fig 6-3), one module each: ``bed`` (jet and bubbling zones),
``freeboard`` (entrainment), ``cyclone`` (attrition and separation), ``deadtime`` (the delay line of the freeboard,
cyclones and recycle legs) and ``makeup``.

Each unit has its parameters as a typed :class:`typing.NamedTuple` (numba passes it by value), a Python builder
``parameters(...)`` that fills it for a schedule segment, and numba-compiled step functions that act on the class
arrays (mass m_i [kg], number proxy n_i = m_i/d_i³ [kg m⁻³]). :mod:`labreduce.pbm.flowsheet` wires them and
:mod:`labreduce.pbm.solver` advances them.
"""
