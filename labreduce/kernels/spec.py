"""The vocabulary of kernel types: the record that declares one type, its parameters, inputs and bounds.

A :class:`KernelType` is everything labreduce knows about one kind of kernel, in one place: its parameters with
their SI dimension, the equation (thesis number), the evaluator and transition-velocity functions, the values the
equations cannot take, and the binding of its parameters to the PBM's constants. The types themselves are declared
in :mod:`labreduce.kernels.types`; every dispatch on a kernel's type is a lookup there.

Dimensions are pint dimensionality dicts over ``[mass]``, ``[length]``, ``[time]``; an empty dict is dimensionless.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

FORMAT = "labreduce-kernels"
SCHEMA_VERSION = 1
SOURCES = ("fit", "thesis", "simulation")

DIMLESS: dict = {}
LENGTH = {"[length]": 1}
VELOCITY = {"[length]": 1, "[time]": -1}
DENSITY = {"[mass]": 1, "[length]": -3}
PER_SECOND = {"[time]": -1}
BREAKABILITY = {"[time]": 2, "[mass]": -1}  # m^2/J = s^2/kg
C_BB = {"[mass]": 1, "[length]": -1, "[time]": -2}  # kg m^-1 s^-2
ANGLE = DIMLESS  # radians are dimensionless in pint
TEMPERATURE = {"[temperature]": 1}


@dataclass(frozen=True)
class Bound:
    """A value the equations cannot take: ``allowed(v)`` is False for it; ``message`` may name ``{name}``."""

    allowed: Callable[[float], bool]
    message: str
    expected: str | None = None


POSITIVE = Bound(lambda v: v > 0, "{name} must be positive", "> 0")
NON_NEGATIVE_SHAPE = Bound(lambda v: v >= 0, "beta shape parameters must be >= 0")
WEIGHT = Bound(lambda v: 0.0 <= v <= 1.0, "mixture weight outside [0, 1]", "0..1")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, SI dimension (or a function of the parameters it depends on), meaning [unit]."""

    name: str
    dimension: dict | Callable[[Mapping[str, float]], dict]
    meaning: str
    depends_on: tuple[str, ...] = ()  # parameters the dimension depends on (must be valid first)
    bound: Bound | None = None  # values the equations cannot take


@dataclass(frozen=True)
class InputSpec:
    """One input the kernel is evaluated at: name, SI dimension, meaning [unit], default."""

    name: str
    dimension: dict
    meaning: str
    default: float | None = None  # None: required (or taken from the parameter of the same name)


@dataclass(frozen=True)
class PBMBinding:
    """How a kernel of this type sets the PBM's constants (:class:`labreduce.pbm.kernels.AttritionKernels`).

    ``fields``: (kernel parameter, PBM field) copied when the kernel has the parameter; ``fallback``: copied only
    when no other kernel of the set gave that field; ``derive(params, constants_so_far)``: further fields computed
    from the parameters; ``keep_all``: several kernels of the type are roles (bed and cyclone debris PSDs), all used.
    """

    fields: tuple[tuple[str, str], ...] = ()
    fallback: tuple[tuple[str, str], ...] = ()
    derive: Callable[[Mapping[str, float], Mapping[str, float]], dict] | None = None
    keep_all: bool = False

    def constants(self, p: Mapping[str, float], chosen: dict, base: Mapping[str, float]) -> None:
        """Add the PBM constants of a kernel with SI parameters ``p`` to ``chosen`` (``base``: the defaults)."""
        chosen.update({dst: p[src] for src, dst in self.fields if src in p})
        if self.derive is not None:
            chosen.update(self.derive(p, {**base, **chosen}))
        for src, dst in self.fallback:
            if src in p:
                chosen.setdefault(dst, p[src])


@dataclass(frozen=True)
class KernelType:
    """Everything about one kernel type (see the module docstring)."""

    name: str
    equation: str
    params: tuple[ParamSpec, ...]
    required: tuple[tuple[str, ...], ...]  # alternatives: at least one group must be complete
    inputs: tuple[InputSpec, ...]
    output: str
    output_unit: str
    evaluator: Callable  # evaluator(params_si, **inputs) -> output
    pbm: PBMBinding = PBMBinding()
    threshold: Callable | None = None  # transition velocity [m/s]: threshold(params_si, **inputs)
    intercept: str | None = None  # the parameter whose value <= 0 means "no transition velocity"
    velocity_inputs: tuple[str, ...] = ()  # inputs (and spellings) a transition velocity is not evaluated at
    aliases: dict = field(default_factory=dict)  # other spellings of inputs: {alias: canonical}
    extra_validity: dict = field(default_factory=dict)  # further quantities validity may name (not inputs)

    def param(self, name: str) -> ParamSpec | None:
        return next((p for p in self.params if p.name == name), None)

    def canonical_input(self, name: str) -> str:
        return self.aliases.get(name, name)

    def input(self, name: str) -> InputSpec | None:
        name = self.canonical_input(name)
        return next((i for i in self.inputs if i.name == name), None)

    def schema_part(self) -> dict:
        """This type's part of the JSON schema: its kernels name every parameter of one required group."""
        groups = [{"required": list(g)} for g in self.required]
        need = groups[0] if len(groups) == 1 else {"anyOf": groups}
        return {"if": {"properties": {"type": {"const": self.name}}}, "then": {"properties": {"parameters": need}}}

    @property
    def param_names(self) -> list[str]:
        return [p.name for p in self.params]

    @property
    def input_names(self) -> list[str]:
        return [i.name for i in self.inputs]


def c_jet_dimension(p: Mapping[str, float]) -> dict:
    """Dimension of c_jet for exponents x, y: αH/K_c² c ρ u^x d^y is s⁻¹, so c is s^(x−3) m^(3−x−y)."""
    x, y = float(p["x"]), float(p["y"])
    return {"[time]": x - 3.0, "[length]": 3.0 - x - y}


def c_cyc_dimension(p: Mapping[str, float]) -> dict:
    """Dimension of c_cyc: αH/K_c² c u^a d^b μ^c is dimensionless, so c is kg s^(a−2) m^(−a−b)."""
    a, b = float(p["exp_u"]), float(p["exp_d"])
    return {"[mass]": 1.0, "[time]": a - 2.0, "[length]": -a - b}
