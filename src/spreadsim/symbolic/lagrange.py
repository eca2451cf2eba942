"""Euler–Lagrange equations from energies, stopping at ``M(q, p) q̈ = f(q, q̇, t, u, p)``.

A :class:`LagrangeModel` holds the kinetic energy ``T``, potential energy ``V``,
Rayleigh dissipation ``D`` and generalized input forces ``Q`` in plain sympy symbols
(coordinates ``q``, speeds ``u = q̇``). :func:`derive` forms

    d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ = Q,    L = T − V,

and splits it into the mass matrix ``M = ∂²T/∂q̇∂q̇`` and the forcing ``f`` (everything
that does not multiply ``q̈``, moved to the right-hand side). The time derivative is
taken by the chain rule over (q, q̇), so no ``Function`` objects leak into the result.
The rows are kept as expanded polynomials in sin/cos of the angles; sin² + cos² pairs
are collapsed by polynomial reduction, not by ``trigsimp`` (rigid5 and flex7 derive in
well under a second; ``benchmarks/bench_equations.py`` compares with the old path).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import sympy as sp

__all__ = ["LagrangeModel", "Excitation", "EquationsOfMotion", "derive"]


@dataclass(frozen=True)
class Excitation:
    """Prescribed displacements that enter a model's energies rather than its forces.

    A rail-profile (or support) displacement ``r`` under a spring-damper changes the
    spring's stretch from ``w`` to ``w − r``: ``V`` and ``D`` become functions of
    ``r`` and ``ṙ``. :func:`derive` does not use this (the simulation has no such
    inputs); the vibration linearization differentiates it.

    Attributes
    ----------
    inputs : the displacement symbols r [m]
    rates : their time derivatives ṙ (symbols named ``<r>_dot``) [m/s]
    V, D : potential energy and dissipation with the inputs; equal to the model's
        ``V`` and ``D`` at ``r = ṙ = 0``
    outputs : the model's ``extra_outputs`` whose value depends on the inputs,
        written with them (e.g. the beam deflection ``w − r``)
    descriptions : meaning + unit of every input symbol name
    """

    inputs: tuple[sp.Symbol, ...]
    rates: tuple[sp.Symbol, ...]
    V: sp.Expr
    D: sp.Expr
    outputs: dict[str, sp.Expr] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class LagrangeModel:
    """Energies and generalized forces of a holonomic mechanical system.

    Attributes
    ----------
    name : model identifier (``rigid5``, ``flex7``)
    coordinates : generalized coordinates q, in state order
    speeds : their time derivatives q̇ (symbols named ``<q>_dot``)
    parameters : model parameters in the order of the numeric parameter vector
    inputs : external inputs (drive forces) in the order of the input vector
    T, V, D : kinetic energy, potential energy, Rayleigh dissipation function
    Q : generalized forces of the inputs, one per coordinate
    descriptions : human-readable meaning + unit of every symbol name
    extra_outputs : named expressions of (q, q̇, p) to output (hopper position, ...)
    energy_parts : ``{"kinetic"|"potential"|"dissipation": {part: expr}}`` whose sums
        are T, V, D; used for the modal energy tables of the vibration analysis
    excitation : prescribed displacement inputs in V and D (rail profile), or None
    """

    name: str
    coordinates: tuple[sp.Symbol, ...]
    speeds: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    T: sp.Expr
    V: sp.Expr
    D: sp.Expr
    Q: tuple[sp.Expr, ...]
    descriptions: dict[str, str] = field(default_factory=dict)
    extra_outputs: dict[str, sp.Expr] = field(default_factory=dict)
    energy_parts: dict[str, dict[str, sp.Expr]] = field(default_factory=dict)
    excitation: Excitation | None = None


@dataclass(frozen=True)
class EquationsOfMotion:
    """``M q̈ = f`` of a :class:`LagrangeModel` (``M`` symmetric positive definite)."""

    model: LagrangeModel
    mass_matrix: sp.Matrix
    forcing: sp.Matrix

    @property
    def accelerations(self) -> tuple[sp.Symbol, ...]:
        return tuple(sp.Symbol(f"{q.name}_ddot") for q in self.model.coordinates)

    def residual(self) -> sp.Matrix:
        """``M q̈ − f`` with q̈ as ``<q>_ddot`` symbols: the left side of the EL equations."""
        qdd = sp.Matrix(self.accelerations)
        return self.mass_matrix * qdd - self.forcing


def _time_derivative(
    expr: sp.Expr, q: tuple[sp.Symbol, ...], u: tuple[sp.Symbol, ...], udot: tuple[sp.Symbol, ...]
) -> sp.Expr:
    return sum((sp.diff(expr, qi) * ui + sp.diff(expr, ui) * udi for qi, ui, udi in zip(q, u, udot)), sp.Integer(0))


#: A term of an expanded sum: (exponents of sin(a_0), cos(a_0), sin(a_1), ...; the rest).
_Key = tuple[tuple[int, ...], sp.Expr]


def _trig_terms(expr: sp.Expr, angles: tuple[sp.Expr, ...]) -> dict[_Key, sp.Expr]:
    """Split an expanded sum into ``{(trig exponents, rest): rational coefficient}``.

    The rest is the product of every other factor (parameters, speeds, rational
    functions of x, square roots); its canonical sympy form makes equal rests equal keys.
    """
    slot = {}
    for k, a in enumerate(angles):
        slot[sp.sin(a)], slot[sp.cos(a)] = 2 * k, 2 * k + 1
    poly: dict[_Key, sp.Expr] = {}
    for term in sp.Add.make_args(expr):
        coeff, factors = term.as_coeff_mul()
        exps = [0] * (2 * len(angles))
        rest = []
        for factor in factors:
            base, exp = factor.as_base_exp()
            if base in slot and exp.is_Integer and exp > 0:
                exps[slot[base]] += int(exp)
            else:
                rest.append(factor)
        key = (tuple(exps), sp.Mul(*rest))
        poly[key] = poly.get(key, sp.Integer(0)) + coeff
    return {key: c for key, c in poly.items() if c != 0}


def _reduce_square(poly: dict[_Key, sp.Expr], drop: int, keep: int) -> dict[_Key, sp.Expr]:
    """Rewrite every ``t_drop²`` as ``1 − t_keep²`` (t = sin or cos of one angle).

    Exact: it is the reduction modulo sin² + cos² − 1, highest powers first so that a
    term is never revisited; terms that cancel disappear.
    """
    poly = dict(poly)
    top = max((exps[drop] for exps, _ in poly), default=0)
    for level in range(top, 1, -1):
        for key in [key for key in poly if key[0][drop] == level]:
            coeff = poly.pop(key)
            exps, rest = key
            lower = list(exps)
            lower[drop] -= 2
            swapped = list(lower)
            swapped[keep] += 2
            for target, sign in ((tuple(lower), 1), (tuple(swapped), -1)):
                value = poly.get((target, rest), sp.Integer(0)) + sign * coeff
                if value == 0:
                    poly.pop((target, rest), None)
                else:
                    poly[(target, rest)] = value
    return poly


def _reduce_trig(expr: sp.Expr) -> sp.Expr:
    """Collapse sin²+cos² pairs of an expanded sum: the shortest exact form.

    Per angle a the sum is left as is, or every sin²a is replaced by 1 − cos²a, or every
    cos²a by 1 − sin²a; the combination with the fewest terms (then lowest trig degree)
    wins. This is what ``trigsimp`` achieved on these energies' derivatives, at
    polynomial-arithmetic cost instead of its search over trig identities
    (seconds per entry on flex7's beam terms).
    """
    angles = tuple(sorted({f.args[0] for f in expr.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key))
    if not angles:
        return expr
    best = poly = _trig_terms(expr, angles)

    def cost(p: dict[_Key, sp.Expr]) -> tuple[int, int]:
        return len(p), sum(sum(exps) for exps, _ in p)

    for modes in itertools.product((None, 0, 1), repeat=len(angles)):
        if all(mode is None for mode in modes):
            continue
        reduced = poly
        for k, mode in enumerate(modes):
            if mode is not None:
                reduced = _reduce_square(reduced, 2 * k + mode, 2 * k + 1 - mode)
        if cost(reduced) < cost(best):
            best = reduced
    trig = [f(a) for a in angles for f in (sp.sin, sp.cos)]
    return sp.Add(*(coeff * rest * sp.Mul(*(t**e for t, e in zip(trig, exps))) for (exps, rest), coeff in best.items()))


def _tidy(expr: sp.Expr) -> sp.Expr:
    """Collapse sin²+cos² pairs (:func:`_reduce_trig`) and pull out common factors."""
    return sp.factor_terms(sp.expand(_reduce_trig(sp.expand(expr))))


def derive(model: LagrangeModel, simplify: bool = True) -> EquationsOfMotion:
    """Derive ``M`` and ``f`` of ``model`` from its Lagrangian.

    Parameters
    ----------
    model
        Energies and generalized forces.
    simplify
        Collapse sin²+cos² pairs (:func:`_reduce_trig`, an exact polynomial reduction:
        no ``trigsimp`` or global ``simplify``, which cost seconds per entry) and
        factor common terms; this changes no value and keeps the generated code short.
    """
    q, u = model.coordinates, model.speeds
    qdd = tuple(sp.Symbol(f"{qi.name}_ddot") for qi in q)
    lagrangian = model.T - model.V
    rows = []
    for i, (qi, ui) in enumerate(zip(q, u)):
        dL_du = sp.diff(lagrangian, ui)
        row = _time_derivative(dL_du, q, u, qdd) - sp.diff(lagrangian, qi) + sp.diff(model.D, ui) - model.Q[i]
        rows.append(sp.expand(row))
    residual = sp.Matrix(rows)
    mass = residual.jacobian(qdd)
    forcing = -(residual - mass * sp.Matrix(qdd))
    forcing = forcing.applyfunc(sp.expand)
    if simplify:
        mass = mass.applyfunc(_tidy)
        forcing = forcing.applyfunc(_tidy)
    return EquationsOfMotion(model=model, mass_matrix=mass, forcing=forcing)
