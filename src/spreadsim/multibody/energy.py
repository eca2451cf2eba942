"""Energy account of a multibody run, from the exudyn model's items.

Every item of the model is accounted for by its type, so that parts added to the model
(slosh bodies, more connectors) are counted without a change here:

* kinetic energy: rigid bodies ``½ m v_c² + ½ ωᵀ J ω`` (velocity of the centre of mass,
  body-fixed angular velocity and inertia), mass points ``½ m v²``, and every generic ODE2
  object ``½ q̇ᵀ M q̇`` over its nodes' coordinates (the beams' modal superelements with
  their support frames, the trolley wheels' spin, the drive lines, the slosh modes);
* potential energy: gravity ``-m g·r_c`` of the bodies with a mass-proportional load,
  ``½ qᵀ K q - fᵀ q`` of the generic objects (beam strain, slosh springs, the beams' own
  weight as a constant force), the hanger spring ``½ k (L - L_0)²``, the wheel-rail
  contacts ``½ Σ k_i d_i²`` (the normal spring only in compression when the contact is
  unilateral) and the gear-rack meshes ``½ k d²``;
* work supplied: the drives (the motor's load plus its servo-loop connector, on the
  pinion's speed), the hopper load (force times the hopper's speed) and the moving
  wheel-rail contact points (below);
* dissipation: every connector's damper (``|c| v²``; of the unilateral normal contact the
  law's force beyond its spring part, times the velocity) and the generic objects'
  ``q̇ᵀ D q̇`` (the beams' material damping, the slosh modes' damping).

Springs and dampers are evaluated with the law each connector declares, from its
measured stretch and velocity, and every damper as a passive one (``|c|``, the power of
a damping matrix only where it dissipates): a model whose elements apply other forces
than they declare, or a damper that feeds energy in, leaves a residual.

**Moving contact points.** A trolley wheel's rail point is moved under the wheel before
every step (weights of the rail stations, or the point on the rigid cart), so the
contact spring's stretch changes by ``-ẋ_w ∂p_rail/∂x`` beside the material motion. The
spring's force has no component along the rail's slope there, so this is work that
enters (or leaves) the model without a force: ``-s · ẋ_w ∂p_rail/∂x`` with ``s`` the
spring force. On a deflected beam it is the weight's component along the slope, which
the model leaves out (a trolley rolling into the sag gains ``½ P δ``); it is accounted
for as supplied work, so that the balance closes.

Ideal constraints (rolling without slip, the beams' joints to the cart, a rigid hanger,
the slosh modes' joint to the suspension point) do no work. Items of a type not listed here (an FFRF body, a user-function load, the
backlash connector) make the account incomplete: :func:`multibody_energy_balance` then
names them instead of a balance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.verdicts import EnergyBalance, cumulative_work

from .energy_sensors import IDEAL_CONSTRAINTS, EnergySensors, _body_of_marker, _matrix, add_energy_sensors

if TYPE_CHECKING:  # only for the annotations
    from .model import SpreaderModel
    from .subsystem import MultibodySubsystem

__all__ = ["EnergySensors", "add_energy_sensors", "multibody_energy_balance", "IDEAL_CONSTRAINTS"]


class _Series:
    """The sensor series of a finished run by item (values without the time column)."""

    def __init__(self, sub: MultibodySubsystem, sensors: EnergySensors) -> None:
        self.sub, self.sensors = sub, sensors
        self.t = np.asarray(sub._sensor("trolley_pos"))[:, 0]

    def _get(self, name: str) -> np.ndarray:
        return np.asarray(self.sub._sensor(name))[:, 1:]

    def node(self, n: int, var: str) -> np.ndarray:
        return self._get(self.sensors.nodes[(int(n), var)])

    def obj(self, o: int, var: str) -> np.ndarray:
        return self._get(self.sensors.objects[(int(o), var)])

    def marker(self, mk: int, var: str) -> np.ndarray:
        return self._get(self.sensors.markers[(int(mk), var)])

    def load(self, ld: int) -> np.ndarray:
        return self._get(self.sensors.loads[ld])


def _rotation(series: _Series, n: int) -> np.ndarray:
    return series.node(n, "RotationMatrix").reshape(-1, 3, 3)


def _rigid_body(series: _Series, item: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic energy and centre-of-mass position of a rigid body."""
    n = int(item["nodeNumber"])
    m = float(item["mass"])
    j = np.asarray(item["inertia"], dtype=float)  # xx yy zz yz xz xy, about the centre of mass
    inertia = np.array([[j[0], j[5], j[4]], [j[5], j[1], j[3]], [j[4], j[3], j[2]]])
    c = np.asarray(item.get("centerOfMass", [0.0, 0.0, 0.0]), dtype=float)
    rot = _rotation(series, n)
    w_local = series.node(n, "AngularVelocityLocal")
    v_c = series.node(n, "Velocity") + np.einsum("kij,kj->ki", rot, np.cross(w_local, c))
    r_c = series.node(n, "Position") + rot @ c
    kinetic = 0.5 * m * np.einsum("ki,ki->k", v_c, v_c) + 0.5 * np.einsum("ki,ij,kj->k", w_local, inertia, w_local)
    return kinetic, r_c


def _generic(series: _Series, item: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kinetic energy, potential energy and damping power of a generic ODE2 object (the
    power of a damping matrix that is not positive semi-definite is counted only where it dissipates)."""
    q = np.concatenate([series.node(int(n), "Coordinates") for n in item["nodeNumbers"]], axis=1)
    v = np.concatenate([series.node(int(n), "Coordinates_t") for n in item["nodeNumbers"]], axis=1)
    n = q.shape[1]
    mass, stiffness, damping = (_matrix(item.get(k, []), n) for k in ("massMatrix", "stiffnessMatrix", "dampingMatrix"))
    force = np.asarray(item.get("forceVector", []), dtype=float)
    force = force if force.size == n else np.zeros(n)
    kinetic = 0.5 * np.einsum("ki,ij,kj->k", v, mass, v)
    potential = 0.5 * np.einsum("ki,ij,kj->k", q, stiffness, q) - q @ force
    return kinetic, potential, np.maximum(np.einsum("ki,ij,kj->k", v, damping, v), 0.0)  # a damper only dissipates


def _cartesian_spring(series: _Series, o: int, item: dict[str, Any], unilateral: bool) -> tuple[np.ndarray, ...]:
    """Spring force, stored energy and damper power of a Cartesian spring-damper, from its
    declared law (``unilateral``: the normal spring and damper push only, as
    :func:`~spreadsim.multibody.model.unilateral_contact`)."""
    d = series.obj(o, "Displacement") - np.asarray(item.get("offset", [0.0, 0.0, 0.0]), dtype=float)
    v = series.obj(o, "Velocity")
    k = np.asarray(item["stiffness"], dtype=float)
    c = np.abs(np.asarray(item["damping"], dtype=float))  # a damper only dissipates
    stretch = d.copy()
    force = k * d + c * v
    if unilateral:
        stretch[:, 2] = np.minimum(stretch[:, 2], 0.0)  # the normal spring acts in compression only
        force[:, 2] = np.where(d[:, 2] >= 0.0, 0.0, np.minimum(force[:, 2], 0.0))
    spring = k * stretch
    return spring, 0.5 * np.einsum("i,ki->k", k, stretch * stretch), np.einsum("ki,ki->k", force - spring, v)


def _rail_slope(model: SpreaderModel, series: _Series, wheel: int) -> np.ndarray:
    """``∂p_rail/∂x`` of wheel ``wheel``'s rail point in global axes at every sample."""
    x_w = series.node(model.trolley_node, "Position")[:, 0] + model.wheel_local[wheel, 0]
    if model.beams != "flexible":
        return _rotation(series, model.cart_node)[:, :, 0]
    beam = model.wheel_beam[wheel]
    fb = model.flex[beam]
    q = series.node(model.beam_modal_nodes[beam], "Coordinates")
    rows = fb.rail_nodes  # (n_stations, n_s)
    u = np.stack([fb.mode_basis[3 * rows + c].mean(axis=1) for c in range(3)], axis=-1)  # (n_st, n_q, 3)
    ref = fb.nodes[rows].mean(axis=1)  # (n_st, 3)
    xs = fb.rail_x
    k = np.clip(np.searchsorted(xs, x_w) - 1, 0, len(xs) - 2)
    dx = (xs[k + 1] - xs[k])[:, None]
    slope_local = (ref[k + 1] - ref[k] + np.einsum("kq,kqc->kc", q, u[k + 1] - u[k])) / dx
    return np.einsum("kij,kj->ki", _rotation(series, model.beam_ref_nodes[beam]), slope_local)


def multibody_energy_balance(sub: MultibodySubsystem, sensors: EnergySensors) -> EnergyBalance | list[str]:
    """The energy account of a finished run of ``sub`` (:mod:`spreadsim.multibody.energy`).

    Parameters
    ----------
    sub
        The subsystem after its run (its stored sensor series).
    sensors
        What :func:`add_energy_sensors` added to its model.

    Returns
    -------
    EnergyBalance or list of str
        The account; or, when the model holds items the account cannot, their names.
    """
    if sensors.unsupported:
        return list(sensors.unsupported)
    model, mbs = sub.model, sub.model.mbs
    series = _Series(sub, sensors)
    t = series.t
    zero = np.zeros_like(t)
    kinetic, gravity = zero.copy(), zero.copy()
    stored: dict[str, np.ndarray] = {}
    supplied: dict[str, np.ndarray] = {}
    dissipated: dict[str, np.ndarray] = {}

    def add(target: dict[str, np.ndarray], name: str, values: np.ndarray) -> None:
        target[name] = target.get(name, zero) + values

    gravity_on = {}
    for ld in range(mbs.systemData.NumberOfLoads()):
        item = mbs.GetLoad(ld)
        if item["loadType"] == "MassProportional":
            body = int(_body_of_marker(mbs, int(item["markerNumber"])))
            gravity_on[body] = gravity_on.get(body, 0.0) + np.asarray(item["loadVector"], dtype=float)
    servo_of = {int(mot.pd): mot for mot in model.motors}
    motor_load_of = {int(mot.load): mot for mot in model.motors}
    contacts = [int(o) for o in model.contacts]
    parts = _part_names(model)
    unilateral = sub.scenario.multibody.unilateral_contact
    for o in range(mbs.systemData.NumberOfObjects()):
        item = mbs.GetObject(o)
        kind = item["objectType"]
        if kind == "RigidBody":
            ke, r_c = _rigid_body(series, item)
            kinetic += ke
            if o in gravity_on:
                gravity -= float(item["mass"]) * (r_c @ gravity_on[o])
        elif kind == "MassPoint":
            v = series.node(int(item["nodeNumber"]), "Velocity")
            kinetic += 0.5 * float(item["mass"]) * np.einsum("ki,ki->k", v, v)
            if o in gravity_on:
                gravity -= float(item["mass"]) * (series.node(int(item["nodeNumber"]), "Position") @ gravity_on[o])
        elif kind == "GenericODE2":
            ke, pe, power = _generic(series, item)
            kinetic += ke
            name = parts.get(o, "other generic bodies")
            if np.any(pe != pe[0]):
                add(stored, f"potential: {name}", pe)
            if np.any(power != 0.0):
                add(dissipated, name, cumulative_work(t, power))
        elif (o, "Velocity") in sensors.objects and kind == "ConnectorCartesianSpringDamper":
            law_unilateral = unilateral and item.get("springForceUserFunction", 0) not in (0, None)
            spring, pe, power = _cartesian_spring(series, o, item, law_unilateral)
            name = parts.get(o, "other connectors")
            add(stored, f"potential: {name}", pe)
            add(dissipated, name, cumulative_work(t, power))
            if o in contacts:
                wheel = contacts.index(o)
                speed = series.node(model.trolley_node, "Velocity")[:, 0]
                drift = speed[:, None] * _rail_slope(model, series, wheel)
                add(
                    supplied,
                    "moving wheel-rail contact points",
                    cumulative_work(t, -np.einsum("ki,ki->k", spring, drift)),
                )
        elif (o, "Velocity") in sensors.objects and kind == "ConnectorCoordinateSpringDamper":
            d = series.obj(o, "Displacement")[:, 0] - float(item.get("offset", 0.0))
            v = series.obj(o, "Velocity")[:, 0]
            if o in servo_of:  # the servo loop: part of the drive, its force on the pinion is -f
                f = series.obj(o, "Force")[:, 0]
                add(supplied, f"drive: {servo_of[o].name}", cumulative_work(t, -f * v))
                continue
            k, c = float(item["stiffness"]), abs(float(item["damping"]))
            name = parts.get(o, "other connectors")
            if k != 0.0:
                add(stored, f"potential: {name}", 0.5 * k * d * d)
            add(dissipated, name, cumulative_work(t, c * v * v))
        elif kind == "ConnectorSpringDamper":
            length = series.obj(o, "Distance")[:, 0]
            rate = np.einsum("ki,ki->k", series.obj(o, "Displacement"), series.obj(o, "Velocity")) / length
            stretch = length - float(item["referenceLength"])
            name = parts.get(o, "other connectors")
            add(stored, f"potential: {name}", 0.5 * float(item["stiffness"]) * stretch * stretch)
            add(dissipated, name, cumulative_work(t, abs(float(item["damping"])) * rate * rate))
    for ld in sensors.loads:
        item = mbs.GetLoad(ld)
        value = series.load(ld)
        mk = int(item["markerNumber"])
        concrete_load = ld in (int(model.hopper_load), int(getattr(model, "suspension_load", -1)))
        if item["loadType"] == "ForceVector" and concrete_load and sub.input_held:
            # one force held over each macro step of a co-simulation, from which the integrator restarts:
            # its work over each output interval is the force times the displacement (sampled at the step ends)
            position = series.marker(mk, "Position")
            steps = np.einsum("ki,ki->k", value[1:], np.diff(position, axis=0))
            add(supplied, "hopper loads", np.concatenate([[0.0], np.cumsum(steps)]))
            continue
        if item["loadType"] == "ForceVector":
            power = np.einsum("ki,ki->k", value, series.marker(mk, "Velocity"))
            name = "hopper loads" if concrete_load else f"load {ld}"
        else:
            n, c = int(mbs.GetMarker(mk)["nodeNumber"]), int(mbs.GetMarker(mk).get("coordinate", 0))
            power = value[:, 0] * series.node(n, "Coordinates_t")[:, c]
            name = f"drive: {motor_load_of[ld].name}" if ld in motor_load_of else f"load {ld}"
        if np.any(power != 0.0) or name.startswith("drive"):
            add(supplied, name, cumulative_work(t, power))
    stored = {"kinetic": kinetic, "potential: gravity": gravity, **stored}
    weight = sum(float(mbs.GetObject(o)["mass"]) * float(np.linalg.norm(g)) for o, g in gravity_on.items())
    floor = 1e-9 * weight * sub.scenario.machine.hopper.length
    return EnergyBalance(t=t, stored=stored, supplied=supplied, dissipated=dissipated, floor=floor)


def _part_names(model: SpreaderModel) -> dict[int, str]:
    """Name of the part each object belongs to, for the account's rows."""
    names: dict[int, str] = {}
    for o in model.contacts:
        names[int(o)] = "trolley wheels on rails"
    for o in model.cart_contacts:
        names[int(o)] = "cart wheels on frame rails"
    for mot in model.motors:
        names[int(mot.mesh)] = "gear-rack meshes"
    for o in model.travel_dampers:
        names[int(o)] = "cart travel resistance"
    names[int(model.hanger_object)] = "hanger"
    mbs = model.mbs
    modal = {int(n) for n in model.beam_modal_nodes}
    spin = {int(n) for n in model.wheel_spin_nodes}
    slosh = {int(n) for n in model.slosh_nodes}
    motors = {int(mot.node) for mot in model.motors}
    for o in range(mbs.systemData.NumberOfObjects()):
        item = mbs.GetObject(o)
        if item["objectType"] != "GenericODE2":
            continue
        nodes = {int(n) for n in item["nodeNumbers"]}
        if nodes & modal:
            names[o] = "beams (elastic)"
        elif nodes & slosh:
            names[o] = "slosh modes"
        elif nodes & spin:
            names[o] = "trolley wheel spin"
        elif nodes & motors:
            names[o] = "drive lines"
    return names
