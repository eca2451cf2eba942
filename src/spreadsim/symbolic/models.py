"""The spreader's Lagrange models: ``rigid5`` (paper eq. 9) and ``flex7`` (paper §5).

Conventions (see ``docs/equations.md`` for the derivation and the paper's typos):

* World axes: X along the cart beams (trolley travel), Y along the frame rails (cart
  travel), Z up. The trolley centroid is at (x, y, 0) in ``rigid5`` and (x, y, z) in
  ``flex7``; x is measured from the left beam support.
* The loaded dispersing device is a point mass m at distance l from the suspension
  point, in the direction (sin θx cos θy, sin θy, −cos θx cos θy) (paper eq. 2).
* l is held by an axial spring ``k_s`` about the rest length ``l_0`` (the paper's
  Q_l = 0 lets the load fall) with damping ``B_l``; potential V_g = −m g l cos θx cos θy
  (paper eq. 9; eq. 6's extra + m g l is not a constant when l is a coordinate).
* ``flex7`` adds the trolley's vertical displacement z and roll θM about X. Each of the
  two beams (rail lines at ±b/2) acts as the point stiffness k(x) = 3EIr/(x²(r−x)²)
  (paper eq. 16 with EI as one symbol, so that every exported string sympifies
  without E and I turning into Euler's number and the imaginary unit) and a damper
  c(x) = 2ζ sqrt(k(x)(M+m)/2). The suspension point hangs h below the trolley centroid,
  so it moves sideways when the trolley rolls: this is the θM–load coupling.
* ``flex7`` also carries an :class:`~spreadsim.symbolic.lagrange.Excitation`: vertical
  rail-profile (or beam-support) displacements ``r_left``, ``r_right`` under the two
  wheel lines, which replace the wheel-line deflection w by ``w − r`` in the beam
  spring and damper energies. The simulation does not use them; the vibration
  linearization does (rail or ground excitation inputs).
"""

from __future__ import annotations

import functools

import sympy as sp

from spreadsim.model_names import ANALYTIC_MODELS
from spreadsim.scenario import Scenario

from .lagrange import EquationsOfMotion, Excitation, LagrangeModel, derive

__all__ = ["MODELS", "build_model", "equations", "parameter_values", "stiffness_k"]

MODELS = ANALYTIC_MODELS

_S = sp.Symbol

# Parameters in the paper's notation where it has one.
M, m, g = _S("M"), _S("m"), _S("g")
B_x, B_y, B_l = _S("B_x"), _S("B_y"), _S("B_l")
k_s, l_0, M_c = _S("k_s"), _S("l_0"), _S("M_c")
EI, r, b, J, h, zeta_b = _S("EI"), _S("r"), _S("b"), _S("J"), _S("h"), _S("zeta_b")
f_x, f_y = _S("f_x"), _S("f_y")
F_hx, F_hy, F_hz = _S("F_hx"), _S("F_hy"), _S("F_hz")

_DESCRIPTIONS = {
    "x": "trolley position along the beams from the left support [m]",
    "y": "cart position along the frame rails [m]",
    "l": "suspension point -> hopper centroid distance [m]",
    "theta_x": "sway angle in the XZ plane [rad]",
    "theta_y": "sway angle out of the XZ plane [rad]",
    "z": "vertical displacement of the trolley centroid (beam deflection, up +) [m]",
    "theta_M": "roll of the trolley about X [rad]",
    "M": "trolley mass [kg]",
    "m": "loaded dispersing-device mass [kg]",
    "g": "gravitational acceleration [m/s^2]",
    "B_x": "trolley travel damping [N s/m]",
    "B_y": "cart travel damping [N s/m]",
    "B_l": "suspension damping along l [N s/m]",
    "k_s": "suspension stiffness along l [N/m]",
    "l_0": "unstretched suspension length [m]",
    "M_c": "cart mass moving in Y [kg]",
    "EI": "flexural rigidity E*I of one cart beam for vertical bending [N m^2]",
    "r": "beam span [m]",
    "b": "distance between the two beams (gauge) [m]",
    "J": "trolley roll inertia about X [kg m^2]",
    "h": "suspension point depth below the trolley centroid [m]",
    "zeta_b": "damping ratio of the beam contact [-]",
    "f_x": "drive force on the trolley along X [N]",
    "f_y": "drive force on the cart along Y [N]",
    "F_hx": "external force on the hopper centroid along X, e.g. concrete slosh load [N]",
    "F_hy": "external force on the hopper centroid along Y [N]",
    "F_hz": "external force on the hopper centroid along Z (up) [N]",
}

#: rail-profile / support displacements under the two wheel lines of flex7
r_left, r_right = _S("r_left"), _S("r_right")
_RAIL_DESCRIPTIONS = {
    "r_left": "vertical rail-profile (or beam-support) displacement under the left wheel line at -b/2, up + [m]",
    "r_right": "vertical rail-profile (or beam-support) displacement under the right wheel line at +b/2, up + [m]",
}

INPUTS = (f_x, f_y, F_hx, F_hy, F_hz)


def _hopper_load(hopper: sp.Matrix, q: tuple[sp.Symbol, ...]) -> list[sp.Expr]:
    """Generalized forces of a force (F_hx, F_hy, F_hz) applied at the hopper centroid."""
    force = sp.Matrix([F_hx, F_hy, F_hz])
    return list(hopper.jacobian(sp.Matrix(q)).T * force)


def stiffness_k(x: sp.Expr) -> sp.Expr:
    """Point stiffness of one simply supported beam at x (paper eq. 16) [N/m]."""
    return 3 * EI * r / (x**2 * (r - x) ** 2)


def _coords(names: tuple[str, ...]) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    q = tuple(_S(n) for n in names)
    u = tuple(_S(f"{n}_dot") for n in names)
    return q, u


def _hopper_direction(theta_x: sp.Symbol, theta_y: sp.Symbol) -> sp.Matrix:
    return sp.Matrix([sp.sin(theta_x) * sp.cos(theta_y), sp.sin(theta_y), -sp.cos(theta_x) * sp.cos(theta_y)])


def _velocity(position: sp.Matrix, q: tuple[sp.Symbol, ...], u: tuple[sp.Symbol, ...]) -> sp.Matrix:
    return position.jacobian(sp.Matrix(q)) * sp.Matrix(u)


def _rigid5() -> LagrangeModel:
    q, u = _coords(("x", "y", "l", "theta_x", "theta_y"))
    x, y, l, tx, ty = q
    xd, yd, ld, _, _ = u
    trolley = sp.Matrix([x, y, 0])
    hopper = trolley + l * _hopper_direction(tx, ty)
    v_t, v_h = _velocity(trolley, q, u), _velocity(hopper, q, u)
    T = (
        sp.Rational(1, 2) * M * (v_t.T * v_t)[0]
        + sp.Rational(1, 2) * M_c * yd**2
        + sp.Rational(1, 2) * m * (v_h.T * v_h)[0]
    )
    V = m * g * hopper[2] + sp.Rational(1, 2) * k_s * (l - l_0) ** 2
    D = sp.Rational(1, 2) * (B_x * xd**2 + B_y * yd**2 + B_l * ld**2)
    drive = [f_x, f_y, 0, 0, 0]
    Q = tuple(sp.sympify(a) + b for a, b in zip(drive, _hopper_load(hopper, q)))
    return LagrangeModel(
        name="rigid5",
        coordinates=q,
        speeds=u,
        parameters=(M, m, g, B_x, B_y, B_l, k_s, l_0, M_c),
        inputs=INPUTS,
        T=T,
        V=V,
        D=D,
        Q=Q,
        descriptions=_DESCRIPTIONS,
        extra_outputs={"hopper_x": hopper[0], "hopper_y": hopper[1], "hopper_z": hopper[2]},
        energy_parts={
            "kinetic": {
                "trolley": sp.Rational(1, 2) * M * (v_t.T * v_t)[0],
                "cart": sp.Rational(1, 2) * M_c * yd**2,
                "hopper": sp.Rational(1, 2) * m * (v_h.T * v_h)[0],
            },
            "potential": {
                "gravity (pendulum)": m * g * hopper[2],
                "suspension": sp.Rational(1, 2) * k_s * (l - l_0) ** 2,
            },
            "dissipation": {
                "trolley travel": sp.Rational(1, 2) * B_x * xd**2,
                "cart travel": sp.Rational(1, 2) * B_y * yd**2,
                "suspension": sp.Rational(1, 2) * B_l * ld**2,
            },
        },
    )


def _flex7() -> LagrangeModel:
    """The ``flex7`` model (paper §5): ``rigid5`` on a trolley that bounces (z) and rolls
    (θM) on the two beams' point springs and dampers, with the rail-profile excitation.

    It is long because it is one symbolic definition read top to bottom like the paper's
    derivation (coordinates, positions, energies, excitation, then the model's record of
    outputs and energy parts, which reuse those expressions); split, the expressions would
    be passed between functions that each mean nothing alone.
    """
    q, u = _coords(("x", "y", "l", "theta_x", "theta_y", "z", "theta_M"))
    x, y, l, tx, ty, z, tM = q
    xd, yd, ld, _, _, zd, tMd = u
    trolley = sp.Matrix([x, y, z])
    suspension = trolley + sp.Matrix([0, h * sp.sin(tM), -h * sp.cos(tM)])
    hopper = suspension + l * _hopper_direction(tx, ty)
    v_t, v_h = _velocity(trolley, q, u), _velocity(hopper, q, u)
    T = (
        sp.Rational(1, 2) * M * (v_t.T * v_t)[0]
        + sp.Rational(1, 2) * J * tMd**2
        + sp.Rational(1, 2) * M_c * yd**2
        + sp.Rational(1, 2) * m * (v_h.T * v_h)[0]
    )
    k = stiffness_k(x)
    w_left = z - b / 2 * sp.sin(tM)  # beam deflection under the wheels at -b/2 and +b/2
    w_right = z + b / 2 * sp.sin(tM)
    c = 2 * zeta_b * sp.sqrt(k * (M + m) / 2)
    wd_left = _velocity(sp.Matrix([w_left]), q, u)[0]
    wd_right = _velocity(sp.Matrix([w_right]), q, u)[0]

    def energies(r_l: sp.Expr, r_r: sp.Expr, rd_l: sp.Expr, rd_r: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        # a rail profile r under a wheel line: the beam spring and damper see w - r
        beams = sp.Rational(1, 2) * k * ((w_left - r_l) ** 2 + (w_right - r_r) ** 2)
        pot = M * g * z + m * g * hopper[2] + beams + sp.Rational(1, 2) * k_s * (l - l_0) ** 2
        beam_damping = sp.Rational(1, 2) * c * ((wd_left - rd_l) ** 2 + (wd_right - rd_r) ** 2)
        return pot, sp.Rational(1, 2) * (B_x * xd**2 + B_y * yd**2 + B_l * ld**2) + beam_damping

    V, D = energies(0, 0, 0, 0)
    rd_left, rd_right = _S("r_left_dot"), _S("r_right_dot")
    V_r, D_r = energies(r_left, r_right, rd_left, rd_right)
    excitation = Excitation(
        inputs=(r_left, r_right),
        rates=(rd_left, rd_right),
        V=V_r,
        D=D_r,
        outputs={"deflection_left": w_left - r_left, "deflection_right": w_right - r_right},
        descriptions=_RAIL_DESCRIPTIONS,
    )
    drive = [f_x, f_y, 0, 0, 0, 0, 0]
    Q = tuple(sp.sympify(a) + b for a, b in zip(drive, _hopper_load(hopper, q)))
    return LagrangeModel(
        name="flex7",
        coordinates=q,
        speeds=u,
        parameters=(M, m, g, B_x, B_y, B_l, k_s, l_0, M_c, EI, r, b, J, h, zeta_b),
        inputs=INPUTS,
        T=T,
        V=V,
        D=D,
        Q=Q,
        descriptions=_DESCRIPTIONS,
        extra_outputs={
            "hopper_x": hopper[0],
            "hopper_y": hopper[1],
            "hopper_z": hopper[2],
            "beam_stiffness": k,
            "deflection_left": w_left,
            "deflection_right": w_right,
        },
        energy_parts={
            "kinetic": {
                "trolley": sp.Rational(1, 2) * M * (v_t.T * v_t)[0] + sp.Rational(1, 2) * J * tMd**2,
                "cart": sp.Rational(1, 2) * M_c * yd**2,
                "hopper": sp.Rational(1, 2) * m * (v_h.T * v_h)[0],
            },
            "potential": {
                "gravity": M * g * z + m * g * hopper[2],
                "beams": sp.Rational(1, 2) * k * (w_left**2 + w_right**2),
                "suspension": sp.Rational(1, 2) * k_s * (l - l_0) ** 2,
            },
            "dissipation": {
                "trolley travel": sp.Rational(1, 2) * B_x * xd**2,
                "cart travel": sp.Rational(1, 2) * B_y * yd**2,
                "suspension": sp.Rational(1, 2) * B_l * ld**2,
                "beams": sp.Rational(1, 2) * c * (wd_left**2 + wd_right**2),
            },
        },
        excitation=excitation,
    )


_BUILDERS = {"rigid5": _rigid5, "flex7": _flex7}


@functools.cache
def build_model(name: str) -> LagrangeModel:
    """The energies of model ``name`` (one of :data:`MODELS`); cached, the model is immutable."""
    try:
        return _BUILDERS[name]()
    except KeyError:
        raise ValueError(f"unknown model {name!r}; accepted: {', '.join(MODELS)}") from None


@functools.cache
def equations(name: str) -> EquationsOfMotion:
    """Derived ``M q̈ = f`` of model ``name`` (cached per process).

    Examples
    --------
    >>> import spreadsim
    >>> eom = spreadsim.equations("rigid5")
    >>> eom.mass_matrix.shape, [str(q) for q in eom.model.coordinates]
    ((5, 5), ['x', 'y', 'l', 'theta_x', 'theta_y'])
    """
    return derive(build_model(name))


def parameter_values(name: str, scenario: Scenario) -> dict[str, float]:
    """Numeric values of model ``name``'s parameters from a scenario (SI units)."""
    from spreadsim.section import section_properties

    mach = scenario.machine
    grav = scenario.environment.gravity
    values = {
        "M": mach.trolley.mass,
        "m": mach.hopper.mass,
        "g": grav,
        "B_x": mach.damping.x,
        "B_y": mach.damping.y,
        "B_l": mach.damping.l,
        "k_s": mach.hopper.suspension_stiffness,
        "l_0": mach.hopper.length - mach.hopper.mass * grav / mach.hopper.suspension_stiffness,
        "M_c": mach.cart.mass,
    }
    if name == "flex7":
        values.update(
            {
                "EI": mach.beams.material.E * section_properties(mach.beams.section).I_yy,
                "r": mach.beams.span,
                "b": mach.beams.gauge,
                "J": mach.trolley.roll_inertia,
                "h": mach.trolley.suspension_offset,
                "zeta_b": mach.beams.damping_ratio,
            }
        )
    model = build_model(name)
    return {p.name: float(values[p.name]) for p in model.parameters}
