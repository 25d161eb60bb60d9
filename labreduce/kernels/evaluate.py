"""Evaluate kernels: one pure function per kernel type, on plain SI floats (or numpy arrays).

Each ``*_rate`` / ``*_extent`` / ``*_density`` function takes the kernel's ``params_si`` mapping and the inputs in
SI units. :func:`evaluate` looks up ``kernel.kind`` (the type's record in :mod:`labreduce.kernels.types`), fills inputs the kernel carries (``rho_p``, ``u_mf``),
converts pint quantities, and checks the inputs against the kernel's validity ranges: outside them it warns
(:class:`KernelValidityWarning`) or, with ``strict=True``, raises :class:`~labreduce.core.errors.InputError`.

References: thesis Eqs 3-14, 4-3, 4-4 (exponent +1/3), 4-45/4-46, 5-25, 6-43, 6-54, 6-60 to 6-62; Ghadiri & Zhang
(2002) for the chipping group.
"""
from __future__ import annotations

import inspect
import math
import warnings
from typing import Mapping

import numpy as np
from scipy.special import gammaln

from labreduce.core.errors import InputError
from labreduce.core.units import ureg
from labreduce.kernels.units import format_dimension, same_dimension
from labreduce.physics import jet as fj
from labreduce.physics.cyclone import cyclone_extent as cyclone_extent_of
from labreduce.physics.cyclone import lumped_group
from labreduce.physics.cyclone import transition_velocity as cyclone_transition_velocity
from labreduce.physics.impact import chipping_extent, transition_velocity


class KernelValidityWarning(UserWarning):
    """A kernel was evaluated outside the range of conditions it was measured over."""


def _arr(x):
    a = np.asarray(x, dtype=float)
    return a if a.ndim else float(a)


def _out(x):
    a = np.asarray(x, dtype=float)
    return a if a.ndim else float(a)


# ------------------------------------------------------------------------------------------- single particle

def single_particle_extent(p: Mapping[str, float], d_p, v_p, rho_p, theta=math.pi / 2, clip: bool = True):
    """Extent of breakage of one impact, R = (αH/K_c²) ρ_p d_p v² sin θ − b_sp (Eq 3-13/3-14, 4-45).

    Parameters
    ----------
    p : mapping
        ``alpha_H_Kc2`` [m²/J], ``b_sp`` [-].
    d_p : float or array
        Particle size [m].
    v_p : float or array
        Impact velocity [m/s] (``v`` is accepted by :func:`evaluate`).
    rho_p : float
        Particle envelope density [kg/m³].
    theta : float or array
        Impact angle to the target plane [rad]; π/2 is a normal impact.
    clip : bool
        Return 0 below the transition velocity (the thesis's v_p > v_p0 condition) instead of the negative line.

    Returns
    -------
    R : float or array
        Extent of breakage [-].
    """
    return _out(chipping_extent(p["alpha_H_Kc2"], p["b_sp"], rho_p, d_p, v_p, _arr(theta), clip=clip))


def single_particle_v0(p: Mapping[str, float], d_p, rho_p, theta=math.pi / 2):
    """Transition velocity v_p0 = sqrt(b_sp / ((αH/K_c²) ρ_p d_p sin θ)) [m/s] (Eq 3-14; inclined, Eq 4-46).

    NaN where b_sp <= 0 (breakage at zero velocity, e.g. dust on non-washed material: undefined)."""
    if p["b_sp"] <= 0:
        return _out(np.full(np.shape(_arr(d_p)), np.nan))
    return _out(transition_velocity(p["alpha_H_Kc2"], p["b_sp"], rho_p, d_p, _arr(theta)))


# ------------------------------------------------------------------------------------------------------- jet

def jet_group(p: Mapping[str, float], u_jet, d_or, n_or=1.0, rho_p=None):
    """Jet unification group X = (αH/K_c²) n_or ρ_p u_jet^x d_or^y (Eq 5-25,
    :func:`labreduce.physics.jet.unification_group`); Ṙ_jet = c_jet X − b_jet."""
    return _out(fj.unification_group(p["alpha_H_Kc2"], rho_p, _arr(u_jet), _arr(d_or), p["x"], p["y"], n_or))


def jet_rate(p: Mapping[str, float], u_jet, d_or, n_or=1.0, rho_p=None, form: str = "line", clip: bool = True):
    """Normalised jet attrition rate Ṙ_jet = (αH/K_c²) c_jet n_or ρ_p u_jet^x d_or^y − b_jet [1/s] (Eq 5-25/6-43,
    :func:`labreduce.physics.jet.jet_attrition_rate`).

    Parameters
    ----------
    p : mapping
        ``alpha_H_Kc2`` [m²/J], ``c_jet`` [s^(x−3) m^(3−x−y)], ``b_jet`` [1/s], ``x``, ``y`` [-].
    u_jet : float or array
        Orifice gas velocity [m/s].
    d_or : float or array
        Orifice diameter [m].
    n_or : float
        Number of orifices (the correlation was measured with one; Eq 6-43 scales linearly).
    rho_p : float
        Particle density [kg/m³].
    form : {"line", "gated"}
        ``"line"``: the fitted straight line with its intercept −b_jet (its zero is u_jet0, Ch. 5/6);
        ``"gated"``: Eq 6-43 as printed, c_jet X without the intercept, zero for u_jet <= u_jet0(d_or).
    clip : bool
        Zero below the transition velocity instead of a negative rate (``form="line"``).
    """
    if form not in ("line", "gated"):
        raise ValueError(f"form must be 'line' or 'gated', got {form!r}")
    R = np.asarray(fj.jet_attrition_rate(p["alpha_H_Kc2"], p["c_jet"], rho_p, _arr(u_jet), _arr(d_or), p["x"],
                                         p["y"], n_or, b_jet=p["b_jet"] if form == "line" else 0.0))
    if form == "line":
        return _out(np.maximum(R, 0.0) if clip else R)
    u0 = np.asarray(jet_u0(p, d_or, n_or, rho_p))
    return _out(np.where(np.asarray(_arr(u_jet)) > u0, R, 0.0))


def jet_u0(p: Mapping[str, float], d_or, n_or=1.0, rho_p=None):
    """Jet transition velocity u_jet0 [m/s] (Ch. 5, §5.4; :func:`labreduce.physics.jet.jet_transition_velocity`);
    0 when the kernel has no threshold term (b_jet <= 0)."""
    if p["b_jet"] <= 0:
        return _out(np.zeros(np.shape(_arr(d_or))))
    return _out(fj.jet_transition_velocity(p["alpha_H_Kc2"], p["c_jet"], p["b_jet"], rho_p, _arr(d_or), p["x"],
                                           p["y"], n_or))


# ---------------------------------------------------------------------------------------------- bubbling bed

def bubbling_bed_rate(p: Mapping[str, float], u_sup, u_mf, clip: bool = True):
    """Normalised bubbling-bed attrition rate, linear in the excess gas velocity [1/s] (Eq 6-54,
    :func:`labreduce.physics.jet.bubbling_bed_rate`).

    Ṙ_bb = (αH/K_c²) c_bb (u_sup − u_mf) when the kernel has ``c_bb``; otherwise, from a measured steady rate, the
    same linear law through the measured point, c_bb = R_bb / ((αH/K_c²)(u_sup_ref − u_mf_ref)) (Merrick & Highley
    1974, Eq 5-3). ``clip``: zero below minimum fluidisation.
    """
    if "c_bb" in p and "alpha_H_Kc2" in p:
        R = fj.bubbling_bed_rate(p["alpha_H_Kc2"], p["c_bb"], _arr(u_sup), _arr(u_mf))
    else:  # the measured point alone: αH/K_c² cancels (unit breakability)
        R = fj.bubbling_bed_rate(1.0, fj.bubbling_bed_constant(p["R_bb"], 1.0, p["u_sup_ref"], p["u_mf_ref"]),
                                 _arr(u_sup), _arr(u_mf))
    return _out(np.maximum(R, 0.0) if clip else R)


# --------------------------------------------------------------------------------------------------- cyclone

def cyclone_group(p: Mapping[str, float], u_cyc_in, d_p, mu):
    """Cyclone group (αH/K_c²) u^exp_u d_p^exp_d μ^exp_mu (thesis: u³/(d_p μ^0.2), Eq 4-3)."""
    return _out(lumped_group(u_cyc_in, d_p, mu, p["alpha_H_Kc2"], _cyclone_exponents(p)))


def cyclone_extent(p: Mapping[str, float], u_cyc_in, d_p, mu, clip: bool = True):
    """Extent of attrition per cyclone pass R_cyc = c_cyc (αH/K_c²) u^a d_p^b μ^c − b_cyc [-] (Eq 4-3/6-69).

    Parameters
    ----------
    p : mapping
        ``alpha_H_Kc2`` [m²/J], ``c_cyc`` [kg s^(a−2) m^(−a−b)], ``b_cyc`` [-], ``exp_u`` (a, 3), ``exp_d`` (b, −1),
        ``exp_mu`` (c, −0.2).
    u_cyc_in : float or array
        Cyclone inlet gas velocity [m/s].
    d_p : float or array
        Particle size [m].
    mu : float or array
        Solids loading [kg solids / kg gas] (Eq 4-2).
    clip : bool
        Zero at or below u_cyc0 instead of a negative extent.
    """
    return _out(cyclone_extent_of(u_cyc_in, d_p, mu, p["alpha_H_Kc2"], p["c_cyc"], p["b_cyc"],
                                  _cyclone_exponents(p), clip=clip))


def cyclone_u0(p: Mapping[str, float], d_p, mu):
    """Cyclone transition velocity u_cyc0 = (b_cyc / (c_cyc (αH/K_c²) d_p^b μ^c))^(1/a) [m/s] (Eq 4-4).

    The thesis prints the exponent as −1/3; the zero of the fitted line needs +1/(exp_u) (see docs/decisions.md).
    """
    if p["b_cyc"] <= 0:
        return _out(np.zeros(np.broadcast(_arr(d_p), _arr(mu)).shape))
    return _out(cyclone_transition_velocity(d_p, mu, p["alpha_H_Kc2"], p["c_cyc"], p["b_cyc"],
                                            _cyclone_exponents(p)))


def _cyclone_exponents(p: Mapping[str, float]) -> dict:
    """The kernel's indices of the lumped group, keyed as :func:`labreduce.physics.cyclone.lumped_group` wants."""
    return {"u": p["exp_u"], "d": p["exp_d"], "mu": p["exp_mu"]}


# ------------------------------------------------------------------------------------------------ debris PSD

def beta_density(d_p, e_a: float, e_b: float, d_max: float, factorials: str = "thesis"):
    """One beta size density on [0, d_max] [1/m] (Eq 6-60; Ray et al. 1987).

    x(d) = (1/d_max) (e_a+e_b+1)!/(e_a! e_b!) (d/d_max)^e_a (1 − d/d_max)^e_b, zero outside [0, d_max].
    ``factorials="thesis"``: integer parts of e_a and e_b in the factorials, as the thesis does (so the density
    does not integrate exactly to 1); ``"gamma"``: Γ functions of the real values (a normalised density).
    """
    d = np.asarray(d_p, dtype=float)
    if factorials == "thesis":
        a, b = math.floor(e_a), math.floor(e_b)
    elif factorials == "gamma":
        a, b = e_a, e_b
    else:
        raise ValueError(f"factorials must be 'thesis' or 'gamma', got {factorials!r}")
    logc = gammaln(a + b + 2.0) - gammaln(a + 1.0) - gammaln(b + 1.0)
    s = np.clip(d / d_max, 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.exp(logc) / d_max * s ** e_a * (1.0 - s) ** e_b
    x = np.where((d >= 0) & (d <= d_max), x, 0.0)
    return _out(x)


def debris_beta_weight(p: Mapping[str, float], X_jet=None) -> float:
    """Weight β of beta 1: the kernel's ``beta``, or β = 1 − c_beta X_jet (Eq 6-62)."""
    if "beta" in p:
        return float(p["beta"])
    if X_jet is None:
        raise InputError("this debris PSD kernel mixes its betas by X_jet (Eq 6-62); give X_jet", field="X_jet",
                         expected="X_jet between 0 and 1")
    return float(1.0 - p["c_beta"] * float(X_jet))


def debris_psd_density(p: Mapping[str, float], d_p, X_jet=None, factorials: str = "thesis"):
    """Debris mass density x^de(d) = β x_beta1 + (1 − β) x_beta2 on [0, d_max] [1/m] (Eq 6-61, 6-62)."""
    beta = debris_beta_weight(p, X_jet)
    x1 = np.asarray(beta_density(d_p, p["e_a1"], p["e_b1"], p["d_max"], factorials))
    x2 = np.asarray(beta_density(d_p, p["e_a2"], p["e_b2"], p["d_max"], factorials))
    return _out(beta * x1 + (1.0 - beta) * x2)


# --------------------------------------------------------------------------------------------------- dispatch

def _si_input(name: str, value, spec) -> object:
    """Accept a plain SI number/array or a pint quantity of the input's dimension."""
    if isinstance(value, ureg.Quantity):
        dim = {k: float(v) for k, v in dict(value.dimensionality).items() if v}
        if not same_dimension(dim, spec.dimension):
            raise InputError(f"input {name} has the wrong dimension", field=name,
                             expected=format_dimension(spec.dimension), got=str(value.units))
        return _arr(value.to_base_units().magnitude)
    return _arr(value)


def check_validity(kernel, inputs: Mapping[str, object], strict: bool = False, rtol: float = 1e-9,
                   stacklevel: int = 2) -> list[str]:
    """Messages for inputs outside the kernel's validity ranges; warns, or raises InputError when ``strict``."""
    out = []
    for q, (lo, hi) in kernel.validity_si.items():
        qi = kernel.kind.canonical_input(q)
        if qi not in inputs or inputs[qi] is None:
            continue
        x = inputs[qi]
        if isinstance(x, float):  # scalar fast path (models call this in loops)
            if x != x:
                continue
            vmin = vmax = x
        else:
            a = np.asarray(x, dtype=float)
            if a.size == 0 or np.all(np.isnan(a)):
                continue
            vmin, vmax = float(np.nanmin(a)), float(np.nanmax(a))
        tol_lo = rtol * abs(lo) if lo is not None else 0.0
        tol_hi = rtol * abs(hi) if hi is not None else 0.0
        if (lo is not None and vmin < lo - tol_lo) or (hi is not None and vmax > hi + tol_hi):
            r = kernel.validity[q]
            msg = (f"kernel '{kernel.name}' evaluated outside its validity range: {q} from {vmin:.6g} to "
                   f"{vmax:.6g} (SI), valid {r.get('min')} .. {r.get('max')} {r.get('unit')}")
            if strict:
                raise InputError(msg, field=f"{kernel.name}.validity.{q}",
                                 expected=f"{r.get('min')} .. {r.get('max')} {r.get('unit')}",
                                 got=f"{vmin:.6g} .. {vmax:.6g} (SI)")
            warnings.warn(msg, KernelValidityWarning, stacklevel=stacklevel)
            out.append(msg)
    return out


_OPTIONS = {"clip", "form", "factorials"}


_SIGNATURES: dict = {}


def _signature(func):
    if func not in _SIGNATURES:
        _SIGNATURES[func] = inspect.signature(func).parameters
    return _SIGNATURES[func]


def _prepare(kernel, inputs: dict, strict: bool, func) -> dict:
    kt = kernel.kind
    p = kernel.params_si
    sig = _signature(func)
    args = {}
    for name, value in inputs.items():
        if name in _OPTIONS and name in sig:
            args[name] = value
            continue
        name = kt.canonical_input(name)
        if name in args:
            raise InputError(f"input '{name}' given twice (under two spellings)", field=name)
        spec = kt.input(name)
        if spec is None or name not in sig:
            raise InputError(f"'{name}' is not an input of a {kt.name} kernel", field=name,
                             expected=", ".join(i for i in kt.input_names if i in sig))
        args[name] = _si_input(name, value, spec)
    for spec in kt.inputs:
        if spec.name not in sig or spec.name in args:
            continue
        if spec.name in p:  # the kernel carries it (rho_p, u_mf)
            args[spec.name] = p[spec.name]
        elif spec.default is not None:
            args[spec.name] = spec.default
        elif sig[spec.name].default is inspect.Parameter.empty or spec.name in ("rho_p", "u_mf"):
            if spec.name == "X_jet" and "beta" in p:
                continue
            raise InputError(f"a {kt.name} kernel needs the input '{spec.name}' ({spec.meaning})",
                             field=spec.name, expected=spec.meaning)
    check_validity(kernel, args, strict=strict, stacklevel=4)  # point at the caller of evaluate()
    return args


def evaluate(kernel, strict: bool = False, **inputs):
    """Evaluate ``kernel`` at ``inputs`` (SI floats/arrays or pint quantities) with its type's evaluator.

    single_particle → R [-] (:func:`single_particle_extent`: d_p, v_p (or v), rho_p, theta);
    jet → Ṙ_jet [1/s] (:func:`jet_rate`: u_jet, d_or, n_or, rho_p; ``form``);
    bubbling_bed → Ṙ_bb [1/s] (:func:`bubbling_bed_rate`: u_sup, u_mf);
    cyclone → R_cyc per pass [-] (:func:`cyclone_extent`: u_cyc_in, d_p, mu);
    debris_psd → x^de [1/m] (:func:`debris_psd_density`: d_p, X_jet; ``factorials``).

    Outside the validity ranges: a :class:`KernelValidityWarning`, or InputError with ``strict=True``.
    """
    func = kernel.kind.evaluator
    args = _prepare(kernel, dict(inputs), strict, func)
    return func(kernel.params_si, **args)


def threshold(kernel, strict: bool = False, **inputs):
    """The transition velocity of a kernel (v_p0, u_jet0 or u_cyc0, m/s) at ``inputs``."""
    func = kernel.kind.threshold
    if func is None:
        raise InputError(f"a {kernel.type} kernel has no transition velocity", field="type")
    args = _prepare(kernel, dict(inputs), strict, func)
    return func(kernel.params_si, **args)


def uncertainty(kernel, strict: bool = False, **inputs):
    """Kernel value and its standard error from the parameter covariance (first-order delta method).

    σ² = J C Jᵀ with J the derivatives of the unclipped kernel with respect to the parameters named in the
    covariance (central differences), C the covariance in SI. For the straight-line kernels this is exactly the
    standard error of the fitted mean line at the same abscissa. Without a covariance, the parameters' ``stderr``
    are used as independent; without either the standard error is NaN.

    Returns
    -------
    value, stderr : float or array
        The unclipped kernel value and its standard error, in the units of :func:`evaluate`.
    """
    func = kernel.kind.evaluator
    args = _prepare(kernel, dict(inputs), strict, func)
    if "clip" in _signature(func):
        args["clip"] = False
    p = dict(kernel.params_si)
    value = np.asarray(func(p, **args), dtype=float)
    cov = kernel.covariance_si
    if cov is not None:
        names, C = cov
    else:
        se = {n: s for n, s in kernel.stderr_si.items() if s is not None}
        names, C = list(se), np.diag([se[n] ** 2 for n in se])
    if not names:
        return _out(value), _out(np.full(value.shape, np.nan))
    J = []
    for n in names:
        h = 1e-6 * abs(p[n]) if p[n] != 0 else 1e-6 * math.sqrt(max(float(C[names.index(n)][names.index(n)]),
                                                                         1e-300))
        hi, lo = dict(p), dict(p)
        hi[n] += h
        lo[n] -= h
        J.append((np.asarray(func(hi, **args), float) - np.asarray(func(lo, **args), float)) / (2 * h))
    J = np.asarray(J)
    var = np.einsum("i...,ij,j...->...", J, np.asarray(C, float), J)
    return _out(value), _out(np.sqrt(np.maximum(var, 0.0)))
