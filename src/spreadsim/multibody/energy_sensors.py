"""The sensors of a multibody run's energy account, added to the model before assembly.

Owns :class:`EnergySensors` and :func:`add_energy_sensors`: which exudyn items the account
of :mod:`spreadsim.multibody.energy` can hold, and the node, object, marker and load sensors
it reads after the run. The subsystem (:mod:`spreadsim.multibody.subsystem`) adds them in its
``init``; the account, above the subsystem, reads the finished run's series.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # only for the annotation
    from .model import SpreaderModel

__all__ = ["EnergySensors", "add_energy_sensors", "IDEAL_CONSTRAINTS"]

#: exudyn object types that do no work (ideal scleronomic constraints) or hold nothing; every
#: ``Joint*`` type (generic, spherical, revolute, ...) too
IDEAL_CONSTRAINTS = (
    "Ground",
    "ConnectorCoordinate",
    "ConnectorDistance",
    "CoordinateConstraint",
)

_PREFIX = "energy:"


@dataclass
class EnergySensors:
    """What :func:`add_energy_sensors` added: sensor names per item, and the items it cannot account for."""

    nodes: dict[tuple[int, str], str] = field(default_factory=dict)
    objects: dict[tuple[int, str], str] = field(default_factory=dict)
    markers: dict[tuple[int, str], str] = field(default_factory=dict)
    loads: dict[int, str] = field(default_factory=dict)
    unsupported: list[str] = field(default_factory=list)


def _matrix(value: Any, n: int) -> np.ndarray:
    """A generic object's matrix parameter as a dense ``(n, n)`` array (empty: zeros;
    sparse triplets ``[row, column, value]``: assembled)."""
    if hasattr(value, "GetPythonObject"):  # an exudyn MatrixContainer
        value = value.GetPythonObject()
    if isinstance(value, dict):  # sparse: {"numberOfRows", "numberOfColumns", "triplets"}
        value = value.get("triplets", [])
        if np.size(value) == 0:
            return np.zeros((n, n))
    a = np.asarray(value, dtype=float)
    if a.size == 0:
        return np.zeros((n, n))
    if a.shape == (n, n):
        return a
    out = np.zeros((n, n))
    for r, c, v in a.reshape(-1, 3):
        out[int(r), int(c)] += v
    return out


def _body_of_marker(mbs: Any, marker: int) -> int | None:
    return mbs.GetMarker(marker).get("bodyNumber")


def add_energy_sensors(model: SpreaderModel) -> EnergySensors:
    """Add the sensors the energy account reads to ``model.sensors`` (before assembly).

    Parameters
    ----------
    model
        The built model.

    Returns
    -------
    EnergySensors
        The sensor names by item; ``unsupported`` lists the items the account cannot hold.
    """
    import exudyn as exu
    from exudyn import itemInterface as ii

    mbs, ov = model.mbs, exu.OutputVariableType
    out = EnergySensors()
    for name, index in model.sensors.items():  # the run's own sensors serve where they measure the same
        item = mbs.GetSensor(index)
        var = str(item.get("outputVariableType", "")).split(".")[-1].split(":")[0]
        if item.get("sensorType") == "Node":
            out.nodes.setdefault((int(item["nodeNumber"]), var), name)
        elif item.get("sensorType") == "Object":
            out.objects.setdefault((int(item["objectNumber"]), var), name)

    def node(n: int, var: str) -> None:
        n = int(n)
        if (n, var) not in out.nodes:
            name = f"{_PREFIX}node{n}:{var}"
            model.sensors[name] = mbs.AddSensor(
                ii.SensorNode(nodeNumber=n, outputVariableType=getattr(ov, var), storeInternal=True, writeToFile=False)
            )
            out.nodes[(n, var)] = name

    def obj(o: int, var: str) -> None:
        o = int(o)
        if (o, var) in out.objects:
            return
        name = f"{_PREFIX}object{o}:{var}"
        model.sensors[name] = mbs.AddSensor(
            ii.SensorObject(objectNumber=o, outputVariableType=getattr(ov, var), storeInternal=True, writeToFile=False)
        )
        out.objects[(o, var)] = name

    def marker(mk: int, var: str) -> None:
        mk = int(mk)
        name = f"{_PREFIX}marker{mk}:{var}"
        model.sensors[name] = mbs.AddSensor(
            ii.SensorMarker(markerNumber=mk, outputVariableType=getattr(ov, var), storeInternal=True, writeToFile=False)
        )
        out.markers[(mk, var)] = name

    def rigid_body_node(n: int) -> None:
        for var in ("Position", "Velocity", "AngularVelocityLocal", "RotationMatrix"):
            node(n, var)

    for o in range(mbs.systemData.NumberOfObjects()):
        item = mbs.GetObject(o)
        kind = item["objectType"]
        if kind == "RigidBody":
            rigid_body_node(int(item["nodeNumber"]))
        elif kind == "MassPoint":
            node(int(item["nodeNumber"]), "Position")
            node(int(item["nodeNumber"]), "Velocity")
        elif kind == "GenericODE2":
            if any(item.get(k) not in (0, None) for k in ("forceUserFunction", "massMatrixUserFunction")):
                out.unsupported.append(f"object {o} ({kind} with a user function)")
            for n in item["nodeNumbers"]:
                node(int(n), "Coordinates")
                node(int(n), "Coordinates_t")
        elif kind == "FFRFreducedOrder":
            n_q = len(mbs.GetNodeParameter(int(item["nodeNumbers"][1]), "referenceCoordinates"))
            own = [np.any(_matrix(item.get(k, []), n_q)) for k in ("massMatrixReduced", "stiffnessMatrixReduced")]
            if item.get("computeFFRFterms", True) or any(own):
                out.unsupported.append(f"object {o} (FFRF body: its kinetic energy depends on the frame's motion)")
        elif kind in ("ConnectorCartesianSpringDamper", "ConnectorCoordinateSpringDamper"):
            if not item.get("activeConnector", True) and o in {int(h) for h in model.static_holds}:
                continue  # the static solution's holds, off in the run
            servo = o in {int(mot.pd) for mot in model.motors}
            if item.get("springForceUserFunction", 0) not in (0, None) and not servo:
                out.unsupported.append(f"object {o} ({kind} with a user function)")
            for var in ("Displacement", "Velocity", "Force") if servo else ("Displacement", "Velocity"):
                obj(o, var)
        elif kind == "ConnectorSpringDamper":
            if any(float(item.get(k, 0.0)) != 0.0 for k in ("force", "velocityOffset")) or item.get(
                "springForceUserFunction", 0
            ) not in (0, None):
                out.unsupported.append(f"object {o} ({kind} with a constant force or a user function)")
            for var in ("Distance", "Displacement", "Velocity"):
                obj(o, var)
        elif kind not in IDEAL_CONSTRAINTS and not kind.startswith("Joint"):
            out.unsupported.append(f"object {o} ({kind})")
    rigid_body_node(model.trolley_node)  # the moving rail points: the trolley's travel speed and the rails' slope
    rigid_body_node(model.cart_node)
    for n in model.beam_modal_nodes + model.beam_ref_nodes:
        node(n, "Coordinates")
    for n in model.beam_ref_nodes:
        node(n, "RotationMatrix")
    for ld in range(mbs.systemData.NumberOfLoads()):
        item = mbs.GetLoad(ld)
        kind = item["loadType"]
        mk = int(item["markerNumber"])
        if item.get("loadVectorUserFunction", 0) not in (0, None) or item.get("loadUserFunction", 0) not in (0, None):
            out.unsupported.append(f"load {ld} ({kind} with a user function)")
        elif kind == "MassProportional":
            body = mbs.GetObject(int(_body_of_marker(mbs, mk)))
            if body["objectType"] not in ("RigidBody", "MassPoint"):
                out.unsupported.append(f"load {ld} (gravity on a {body['objectType']})")
        elif kind in ("ForceVector", "Coordinate"):
            name = f"{_PREFIX}load{ld}"
            model.sensors[name] = mbs.AddSensor(ii.SensorLoad(loadNumber=ld, storeInternal=True, writeToFile=False))
            out.loads[ld] = name
            if kind == "ForceVector":
                marker(mk, "Velocity")
                marker(mk, "Position")
            else:
                m_item = mbs.GetMarker(mk)
                node(int(m_item["nodeNumber"]), "Coordinates_t")
        else:
            out.unsupported.append(f"load {ld} ({kind})")
    return out
