"""Symbolic models: rigid5 equals the paper's eq. (9); flex7 contains rigid5; exports parse."""

from __future__ import annotations

import json
import random
import time
from pathlib import Path

import pytest
import sympy as sp
from sympy import cos, sin

from spreadsim.symbolic.export import as_dict, to_latex
from spreadsim.symbolic.lagrange import _reduce_trig, derive
from spreadsim.symbolic.models import MODELS, build_model, equations

from .conftest import assert_same_expression


def _paper_eq9() -> list[sp.Expr]:
    """Paper eq. (9), transcribed as printed, as LHS - RHS (Q_l = 0 as printed)."""
    S = sp.Symbol
    M, m, g, B_x, B_y, B_l, f_x, f_y = (S(n) for n in ("M", "m", "g", "B_x", "B_y", "B_l", "f_x", "f_y"))
    l, tx, ty = S("l"), S("theta_x"), S("theta_y")
    xd, yd, ld, txd, tyd = (S(n) for n in ("x_dot", "y_dot", "l_dot", "theta_x_dot", "theta_y_dot"))
    xdd, ydd, ldd, txdd, tydd = (S(n) for n in ("x_ddot", "y_ddot", "l_ddot", "theta_x_ddot", "theta_y_ddot"))
    return [
        (M + m) * xdd + m * l * cos(tx) * cos(ty) * txdd - m * l * sin(tx) * sin(ty) * tydd + m * sin(tx) * cos(ty) * ldd
        + B_x * xd + 2 * m * cos(tx) * cos(ty) * ld * txd - 2 * m * sin(tx) * sin(ty) * ld * tyd - m * l * sin(tx) * cos(ty) * txd**2
        - 2 * m * l * cos(tx) * sin(ty) * txd * tyd - m * l * sin(tx) * cos(ty) * tyd**2 - f_x,
        (M + m) * ydd + m * l * cos(ty) * tydd + m * sin(ty) * ldd + B_y * yd + 2 * m * cos(ty) * ld * tyd - m * l * sin(ty) * tyd**2 - f_y,
        m * ldd + m * sin(tx) * cos(ty) * xdd + m * sin(ty) * ydd + B_l * ld - m * l * cos(ty) ** 2 * txd**2
        - m * g * cos(tx) * cos(ty) - m * l * tyd**2,
        m * l**2 * cos(ty) ** 2 * txdd + m * l * cos(tx) * cos(ty) * xdd - 2 * m * l**2 * sin(ty) * cos(ty) * txd * tyd
        + 2 * m * l * cos(ty) ** 2 * ld * txd + m * g * l * sin(tx) * cos(ty),
        m * l**2 * tydd + m * l * cos(ty) * ydd - m * l * sin(tx) * sin(ty) * xdd + m * l**2 * cos(ty) * sin(ty) * txd**2
        + 2 * m * l * ld * tyd + m * g * l * cos(tx) * sin(ty),
    ]  # fmt: skip


def test_rigid5_equals_paper_eq9_term_by_term():
    residual = equations("rigid5").residual()
    paper_case = {
        sp.Symbol(n): 0 for n in ("k_s", "M_c", "F_hx", "F_hy", "F_hz")
    }  # the paper's Q_l = 0, massless cart, no hopper load
    for ours, paper in zip(residual, _paper_eq9()):
        assert sp.trigsimp(sp.expand(ours.subs(paper_case) - paper)) == 0


def test_rigid5_suspension_spring_enters_only_the_l_equation():
    residual = equations("rigid5").residual()
    k_s, l_0, l = sp.symbols("k_s l_0 l")
    spring = [sp.expand(residual[i] - residual[i].subs(k_s, 0)) for i in range(5)]
    assert spring[:2] == [0, 0] and spring[3:] == [0, 0]
    assert sp.expand(spring[2] - k_s * (l - l_0)) == 0


def test_paper_eq4_is_not_the_derivative_of_eq2():
    """Finding documented in docs/equations.md: eq. (4) drops factors of l."""
    l, tx, ty, ld, txd, tyd = sp.symbols("l theta_x theta_y l_dot theta_x_dot theta_y_dot")
    y_m_dot_true = ld * sin(ty) + l * tyd * cos(ty)  # d/dt of eq. (2) y_m - y
    y_m_dot_paper = ld * sin(ty) + tyd * cos(ty)  # eq. (4) as printed
    assert sp.simplify(y_m_dot_true - y_m_dot_paper) != 0


def test_flex7_contains_rigid5_when_beams_are_rigid():
    """EI -> infinity forces z, theta_M -> 0; then flex7's first five equations are rigid5's."""
    rigid = equations("rigid5").residual()
    flex = equations("flex7").residual()
    frozen = {sp.Symbol(n): 0 for n in ("z", "theta_M", "z_dot", "theta_M_dot", "z_ddot", "theta_M_ddot")}
    for i in range(5):
        assert_same_expression(flex[i].subs(frozen), rigid[i])


def test_flex7_static_equations_give_weight_share_over_k():
    """At rest, the z equation balances (M + m) g against two beams of stiffness k(x)."""
    eom = equations("flex7")
    S = sp.Symbol
    rest = {
        S(n): 0
        for n in (
            "x_dot",
            "y_dot",
            "l_dot",
            "theta_x_dot",
            "theta_y_dot",
            "z_dot",
            "theta_M_dot",
            "theta_x",
            "theta_y",
            "theta_M",
            "f_x",
            "f_y",
            "F_hx",
            "F_hy",
            "F_hz",
        )
    }
    f_z = eom.forcing[5].subs(rest)
    z, x, EI, r, M, m, g = sp.symbols("z x EI r M m g")
    z_static = sp.solve(sp.Eq(f_z, 0), z)[0]
    k = 3 * EI * r / (x**2 * (r - x) ** 2)
    assert_same_expression(z_static, -(M + m) * g / (2 * k))


def test_mass_matrix_symmetric():
    for name in ("rigid5", "flex7"):
        mass = equations(name).mass_matrix
        assert sp.expand(mass - mass.T) == sp.zeros(*mass.shape)


def test_json_export_round_trips_through_sympify():
    for name in ("rigid5", "flex7"):
        data = json.loads(json.dumps(as_dict(name)))
        eom = equations(name)
        assert data["coordinates"][:5] == ["x", "y", "l", "theta_x", "theta_y"]
        assert {"M", "m", "g", "B_x", "B_y", "B_l"} <= set(data["parameters"])
        assert data["inputs"] == ["f_x", "f_y", "F_hx", "F_hy", "F_hz"]
        mass = sp.Matrix([[sp.sympify(e) for e in row] for row in data["mass_matrix"]])
        forcing = sp.Matrix([sp.sympify(e) for e in data["forcing"]])
        assert "E" not in data["parameters"] and "I" not in data["parameters"]
        for a, b in zip(list(mass) + list(forcing), list(eom.mass_matrix) + list(eom.forcing)):
            assert_same_expression(a, b)


def test_latex_export_has_one_equation_per_coordinate():
    for name in ("rigid5", "flex7"):
        tex = to_latex(name)
        n = len(build_model(name).coordinates)
        assert tex.count("= 0 &&") == n
        assert r"\ddot{\theta_x}" in tex


#: M and f of both models as derived before the trigsimp-free path (srepr strings).
REFERENCE = Path(__file__).parent / "data" / "equations_reference.json"


def _reference(name: str) -> tuple[sp.Matrix, sp.Matrix]:
    data = json.loads(REFERENCE.read_text(encoding="utf-8"))["models"][name]
    mass = sp.Matrix([[sp.sympify(e) for e in row] for row in data["mass_matrix"]])
    forcing = sp.Matrix([sp.sympify(e) for e in data["forcing"]])
    return mass, forcing


def _rational_points(exprs: list[sp.Expr], n_points: int = 3, seed: int = 11) -> list[dict[sp.Expr, sp.Rational]]:
    """Exact substitutions for every sin(a), cos(a) and symbol of ``exprs``.

    Angles get rational points of the unit circle (sin = 2t/(1+t²), cos = (1−t²)/(1+t²)),
    so sin² + cos² = 1 holds exactly and trig identities cannot hide a difference;
    the other symbols get distinct rationals (so that r − x ≠ 0).
    """
    rng = random.Random(seed)
    atoms: set[sp.Expr] = set().union(*(sp.expand_trig(e).atoms(sp.sin, sp.cos) for e in exprs))
    angles = sorted({f.args[0] for f in atoms}, key=sp.default_sort_key)
    assert all(a.is_Symbol for a in angles)
    symbols = sorted(set().union(*(e.free_symbols for e in exprs)) - set(angles), key=sp.default_sort_key)
    points = []
    for _ in range(n_points):
        point: dict[sp.Expr, sp.Rational] = {}
        for a in angles:
            t = sp.Rational(rng.randint(1, 40), rng.randint(1, 40))
            point[sp.sin(a)], point[sp.cos(a)] = 2 * t / (1 + t**2), (1 - t**2) / (1 + t**2)
        values = rng.sample(range(1, 400), len(symbols))
        point.update({s: sp.Rational(v, rng.randint(1, 30)) for s, v in zip(symbols, values)})
        points.append(point)
    return points


def _exact_value(expr: sp.Expr, point: dict[sp.Expr, sp.Rational]) -> sp.Expr:
    """``expr`` at ``point`` in exact arithmetic (rationals and square roots of them)."""
    trig = {k: v for k, v in point.items() if not k.is_Symbol}
    plain = {k: v for k, v in point.items() if k.is_Symbol}
    # sin(2a), sin(a ± b) -> products of sin a, cos a first, so that only those atoms remain
    value = sp.expand_trig(expr).xreplace(trig)
    assert not value.atoms(sp.sin, sp.cos), value
    return value.xreplace(plain)


def _exactly_equal(a: sp.Expr, b: sp.Expr, points: list[dict[sp.Expr, sp.Rational]]) -> bool:
    # surds of the same radicand combine automatically, so a zero difference is exactly 0
    return all(sp.expand(_exact_value(a, p) - _exact_value(b, p)) == 0 for p in points)


@pytest.mark.parametrize("name", MODELS)
def test_derived_equations_equal_the_reference_derivation(name):
    """M and f equal the stored result of the pre-change (trigsimp) derivation, exactly."""
    eom = equations(name)
    mass, forcing = _reference(name)
    new, old = list(eom.mass_matrix) + list(eom.forcing), list(mass) + list(forcing)
    points = _rational_points(new + old)
    unequal = [k for k, (a, b) in enumerate(zip(new, old)) if not _exactly_equal(a, b, points)]
    assert unequal == [], f"{name}: entries (row-major M, then f) that differ from the reference: {unequal}"


def test_exact_comparison_detects_a_perturbed_term_and_accepts_an_identity():
    mass, forcing = _reference("rigid5")
    ty = sp.Symbol("theta_y")
    entry = mass[3, 3]  # l**2*m*cos(theta_y)**2
    assert entry.has(cos(ty) ** 2)
    points = _rational_points([entry, forcing[4]])
    assert _exactly_equal(entry.subs(cos(ty) ** 2, 1 - sin(ty) ** 2), entry, points)
    assert not _exactly_equal(entry * (1 + sp.Rational(1, 10**12)), entry, points)
    first, *rest = sp.Add.make_args(sp.expand(forcing[4]))  # the theta_y equation, with sin(theta_x - theta_y) terms
    assert not _exactly_equal(sp.Add(first * sp.Rational(1000001, 1000000), *rest), forcing[4], points)
    assert forcing[4].has(sin(2 * ty))
    assert _exactly_equal(forcing[4].subs(sin(2 * ty), 2 * sin(ty) * cos(ty)), forcing[4], points)
    assert not _exactly_equal(forcing[4].subs(sin(2 * ty), sin(ty) * cos(ty)), forcing[4], points)


@pytest.mark.parametrize("name", MODELS)
def test_derivation_from_scratch_is_fast(name):
    """Deriving without caches costs well under the 10 s goal (0.3-0.6 s CPU when written)."""
    start = time.process_time()  # CPU time: other jobs on the cores do not count
    derive(build_model.__wrapped__(name))
    assert time.process_time() - start < 10.0


def test_trig_reduction_collapses_pythagorean_pairs_without_lengthening():
    a, x, y = sp.symbols("a x y")
    assert _reduce_trig(sp.expand(a * sin(x) ** 2 * cos(y) ** 2 + a * cos(x) ** 2 * cos(y) ** 2)) == a * cos(y) ** 2
    assert _reduce_trig(sp.expand((sin(x) ** 2 + cos(x) ** 2) ** 2)) == 1
    assert _reduce_trig(sp.expand(a * sin(y) * (sin(x) ** 2 + cos(x) ** 2 - 1) + a)) == a
    assert _reduce_trig(a * sin(x) ** 2) == a * sin(x) ** 2  # 1 - cos² would be longer
    assert _reduce_trig(a * x**2 + 1) == a * x**2 + 1
