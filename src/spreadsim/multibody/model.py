"""Builder of the spreader's flexible multibody model in exudyn (the paper's Adams model, §8).

World frame: X along the cart beams from their left support, Y along the frame rails,
Z up; the undeformed rail tops are at Z = 0, the left and right beams' rail lines at
``Y = y_cart -/+ gauge/2``.

Parts (paper numbering) and how each is represented:

* 1 dispersing device: a particle of the loaded mass at its centroid (the paper's §2
  assumption, as in rigid5/flex7), hung from the trolley's suspension point by the
  hanger: an axial spring-damper (``machine.hopper.suspension_stiffness``,
  ``machine.damping.l``) or, with ``multibody.hanger = "rigid"``, a distance constraint.
* 2 trolley frame: rigid body (mass M, inertia diag(J, J, J) about its centroid).
* 3-6 trolley wheels: solid steel discs (``multibody.trolley_wheel_radius``/``_width``)
  on axles fixed in the trolley at ``(±wheelbase/2, ±gauge/2)``: their mass is part of
  M, their spin a coordinate each (``s = radius * angle``, inertia ``½ m r² / r²``) tied to
  the trolley's travel by rolling without slip, so the X drive accelerates
  ``M + 2 m_wheel`` in effect. Each wheel's contact is a moving wheel-rail contact: a spring-damper, normal
  (Z, compression only unless ``multibody.unilateral_contact = false``) and lateral (Y,
  flange guidance), between the wheel point and the rail line of the beam under it. On a flexible beam the rail point is a
  ``MarkerSuperElementPosition`` on the rail-line vertices of the two stations around
  the wheel, whose weights are rewritten before every step.
* 7, 8 flexible cart beams: exudyn ``ObjectFFRFreducedOrder`` from the FE stage's modal
  file (Craig-Bampton, supports applied); with ``multibody.beams = "rigid"`` one rigid
  cart body instead.
* 9 supporting steel beams: one rigid cart body at mid-span to which both beams' frames
  are fixed (fixed joints); its mass is ``machine.cart.mass`` (0 as the paper assumes:
  the beams carry it).
* 10-13 cart wheels: one under each beam end (``(0 | span, ±gauge/2)``, bottom flange
  level), each a contact of the cart body on its frame rail: normal spring-damper (Z,
  compression only like the trolley wheels) and flange guidance (X), free rolling along Y
  (the travel resistance is ``machine.damping.y`` on the cart coordinate). The cart body
  thus bounces, pitches and rolls on its wheels and its wheel loads follow the trolley.
* 15-17 servo motors with 18-20 gear shafts: one coordinate per drive line (the
  pinion's travel on the rack, ``pinion_radius`` times its angle), inertia
  ``motor_inertia * gear_ratio² + pinion_inertia`` about the pinion, a gear-rack mesh
  (coordinate spring-damper; with backlash a ``CoordinateSpringDamperExt`` whose limit
  stops are the tooth flanks) to the trolley X (one motor) or cart Y (two motors, one per frame rail); the
  speed controller is the analytic models' law (feedforward + PD on the trapezoidal
  profile, bandwidth ``drive.*.bandwidth``) on the motor encoder, with the torque limit
  ``drive.*.force_limit * pinion_radius / gear_ratio`` per motor. Axes in ``free`` mode
  have no motor (disengaged).
* 21 frame: ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpreadsimError
from ..scenario import Drive, Scenario, ScenarioError
from .flexbody import FlexibleBeam

__all__ = ["SpreaderModel", "build_model", "unilateral_contact", "trolley_wheel_mass"]


@dataclass
class Motor:
    """One servo drive line (motor + gear shaft + pinion on a rack)."""

    name: str
    axis: str  # "x" (trolley) or "y" (cart)
    node: int
    load: int
    mesh: int
    pd: int
    inertia: float  # about the pinion [kg m^2]
    share: float  # fraction of the axis command carried by this motor
    start: float  # axis position at t = 0 [m]
    torque: float = 0.0  # last motor torque (for output) [N m]


@dataclass
class SpreaderModel:
    """An assembled exudyn model of the spreader with the indices of its parts.

    ``mbs``/``SC`` are the exudyn system; the other fields name nodes, objects,
    markers and sensors for the simulation, the outputs and the linearization.
    """

    scenario: Scenario
    SC: Any
    mbs: Any
    beams: str
    hanger: str
    flex: list[FlexibleBeam]
    beam_objects: list[int]
    beam_modal_nodes: list[int]
    beam_ref_nodes: list[int]
    cart_node: int
    trolley_node: int
    hopper_node: int
    wheel_local: np.ndarray  # (4, 3) wheel points in the trolley frame
    wheel_beam: list[int]  # beam index under each wheel
    rail_markers: list[int]
    rail_rigid_markers: list[int]
    contacts: list[int]
    hanger_object: int
    cart_contacts: list[int] = field(default_factory=list)
    wheel_spin_nodes: list[int] = field(default_factory=list)
    wheel_mass: float = 0.0
    travel_dampers: list[int] = field(default_factory=list)
    motors: list[Motor] = field(default_factory=list)
    hopper_load: int = -1
    hopper_force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sensors: dict[str, int] = field(default_factory=dict)
    x_hold: int = -1
    suspension_marker: int = -1
    static_holds: list[int] = field(default_factory=list)
    slosh_nodes: list[int] = field(default_factory=list)  #: one 1-coordinate node per slosh mode (its relative displacement)
    _symbolic_laws: list[Any] = field(default_factory=list, repr=False)

    @property
    def gauge(self) -> float:
        return self.scenario.machine.beams.gauge

    def __post_init__(self) -> None:
        # read once: the pre-step runs every time step and scenario reads are recorded
        self._gauge = self.scenario.machine.beams.gauge
        self._span = self.scenario.machine.beams.span
        self._wheel_offsets = [float(v) for v in self.wheel_local[:, 0]]
        self._rail_intervals = [-1] * len(self.wheel_local)

    def wheel_x(self) -> list[float]:
        """Current X of the four wheels [m] (trolley X plus the wheel offsets)."""
        import exudyn as exu

        x = float(self.mbs.GetNodeOutput(self.trolley_node, exu.OutputVariableType.Position)[0])
        return [x + dx for dx in self._wheel_offsets]

    def make_contacts_unilateral(self) -> None:
        """Switch the wheels' normal law to compression-only (after the static solution, which
        starts from touching wheels where a one-sided law has no stiffness).

        The law (:func:`unilateral_contact`) is recorded as an exudyn symbolic user function,
        evaluated in C++ without calls back into Python (the Python function cost about
        40 % of a rigid-beam run, identical results)."""
        from exudyn.advancedUtilities import CreateSymbolicUserFunction

        for c in self.contacts + self.cart_contacts:
            law = CreateSymbolicUserFunction(self.mbs, unilateral_contact, "springForceUserFunction", c)
            self._symbolic_laws.append(law)  # exudyn keeps a reference to the expression tree only
            self.mbs.SetObjectParameter(c, "springForceUserFunction", law)

    def update_contacts(self) -> None:
        """Move each wheel's rail point under the wheel (called before every step)."""
        xs = self.wheel_x()
        if self.beams == "flexible":
            for k, marker in enumerate(self.rail_markers):
                interval, nodes, weights = self.flex[self.wheel_beam[k]].rail_marker(float(xs[k]))
                if interval != self._rail_intervals[k]:  # the wheel crossed a station
                    self.mbs.SetMarkerParameter(marker, "meshNodeNumbers", nodes)
                    self._rail_intervals[k] = interval
                self.mbs.SetMarkerParameter(marker, "weightingFactors", weights)
        else:
            span = self._span
            for k, marker in enumerate(self.rail_rigid_markers):
                y = (-0.5 if self.wheel_beam[k] == 0 else 0.5) * self._gauge
                self.mbs.SetMarkerParameter(marker, "localPosition", [float(xs[k]) - 0.5 * span, y, 0.0])  # cart body origin at mid-span


def unilateral_contact(mbs: Any, t: Any, itemNumber: Any, displacement: Any, velocity: Any, stiffness: Any, damping: Any, offset: Any) -> list[Any]:
    """Wheel-rail force law of a ``CartesianSpringDamper``: linear in X and Y, and in Z
    (normal) acting only in compression: zero once the wheel point is above the rail
    point (lift-off) or when the damper would pull. exudyn hands the displacement with the
    connector's ``offset`` already subtracted.

    Written with :mod:`exudyn.symbolic` operations, so that exudyn can record it as a
    symbolic user function (arguments of type ``exudyn.symbolic.Real``/``Vector``); called
    with numbers it returns ``exudyn.symbolic.Real`` values (``float()`` of each).
    """
    import exudyn as exu

    esym = exu.symbolic
    zero = esym.Real(0.0)
    normal = stiffness[2] * displacement[2] + damping[2] * velocity[2]
    return [
        stiffness[0] * displacement[0] + damping[0] * velocity[0],
        stiffness[1] * displacement[1] + damping[1] * velocity[1],
        esym.IfThenElse(displacement[2] >= zero, zero, esym.min(normal, zero)),
    ]


def trolley_wheel_mass(scenario: Scenario) -> float:
    """Mass of one trolley wheel [kg]: a solid disc of the beams' steel,
    ``rho * pi * radius² * width``. Its spin adds ``2 * mass`` (four wheels, ``½ m r²/r²``
    each) to the inertia the X drive accelerates."""
    mb = scenario.multibody
    return scenario.machine.beams.material.rho * math.pi * mb.trolley_wheel_radius**2 * mb.trolley_wheel_width


def _drive_motor_count(d: Drive, axis: str) -> int:
    if d.mode == "free":
        return 0
    return 1 if axis == "x" else 2


def build_model(
    scenario: Scenario,
    flex: list[FlexibleBeam] | None = None,
    *,
    beams: str | None = None,
    hanger: str | None = None,
    beam_gravity: bool = True,
    hold_trolley: bool = False,
    slosh: Any = None,
) -> SpreaderModel:
    """Assemble the exudyn model of ``scenario`` at its initial trolley and cart position.

    Parameters
    ----------
    scenario
        Validated scenario (``machine``, ``multibody``, ``drive``, ``initial``).
    flex
        The two flexible beams (left, right) from :func:`~spreadsim.multibody.flexbody.load_flexible_beam`;
        required when the beams are flexible.
    beams, hanger
        Override ``multibody.beams`` (``"flexible"``/``"rigid"``) and ``multibody.hanger``
        (``"spring"``/``"rigid"``).
    beam_gravity
        Apply gravity to the beams' own mass (off: deflection from the trolley load only).
    hold_trolley
        Fix the trolley's X by a constraint instead of its drive (linearization, "held").
    slosh
        An :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` of the concrete: its
        modes become bodies on the hopper (:func:`add_slosh_bodies`), coupled exactly
        (two-way) inside the model; None: the concrete moves rigidly with the hopper.
    """
    import exudyn as exu
    from exudyn import itemInterface as ii

    mb = scenario.multibody
    beams = beams or mb.beams
    hanger = hanger or mb.hanger
    if beams not in ("flexible", "rigid") or hanger not in ("spring", "rigid"):
        raise ValueError(f"beams must be flexible|rigid and hanger spring|rigid (got {beams!r}, {hanger!r})")
    if beams == "flexible" and (flex is None or len(flex) != 2):
        raise SpreadsimError("multibody: flexible beams need the two beams from the modal file")
    mach = scenario.machine
    g = scenario.environment.gravity
    gvec = [0.0, 0.0, -g]
    b = mach.beams.gauge
    x0, y0 = scenario.initial.x, scenario.initial.y
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ii.ObjectGround())

    def rigid_node(pos: list[float]) -> int:
        return mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=list(pos) + [0.0, 0.0, 0.0], initialVelocities=[0.0] * 6))

    # ---------------------------------------------------------------- cart and beams
    beam_objects: list[int] = []
    beam_modal: list[int] = []
    beam_ref: list[int] = []
    rail_markers: list[int] = []
    rail_rigid: list[int] = []
    if beams == "flexible":
        assert flex is not None
        for k, fb in enumerate(flex):
            y_rail = y0 + (-0.5 if k == 0 else 0.5) * b
            n_ref = rigid_node([0.0, y_rail - fb.rail_y, -fb.rail_z])
            basis, ref_nodes = fb.marker_basis()
            n_mod = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=fb.n_q, referenceCoordinates=[0.0] * fb.n_q, initialCoordinates=[0.0] * fb.n_q, initialCoordinates_t=[0.0] * fb.n_q))
            # the FFRF body gives the rail markers their kinematics in both formulations; as a
            # modal superelement its own terms are off (and its matrices empty) and a
            # constant-matrix object carries them
            ffrf = mb.beam_formulation == "ffrf"
            own = 1.0 if ffrf else 0.0
            K = exu.MatrixContainer()
            K.SetWithDenseMatrix(own * fb.K, useDenseMatrix=False)
            Mm = exu.MatrixContainer()
            Mm.SetWithDenseMatrix(own * fb.M, useDenseMatrix=False)
            D = exu.MatrixContainer()
            D.SetWithDenseMatrix(own * fb.damping_beta(mach.beams.damping_ratio) * fb.K, useDenseMatrix=False)
            obj = mbs.AddObject(
                ii.ObjectFFRFreducedOrder(
                    nodeNumbers=[n_ref, n_mod], stiffnessMatrixReduced=K, massMatrixReduced=Mm, dampingMatrixReduced=D,
                    modeBasis=basis, referencePositions=ref_nodes.reshape(-1), computeFFRFterms=ffrf,
                    **fb.ffrf_invariants(), visualization=ii.VObjectFFRFreducedOrder(show=False),
                )
            )  # fmt: skip
            if not ffrf:
                _add_modal_superelement(mbs, n_ref, n_mod, fb, fb.damping_beta(mach.beams.damping_ratio), gvec if beam_gravity else None)
            elif beam_gravity:
                mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=obj)), loadVector=gvec))
            beam_objects.append(obj)
            beam_modal.append(n_mod)
            beam_ref.append(n_ref)
        # 9 supporting beams: one rigid cart body (mass machine.cart.mass, 0 by default: the
        # beams' own mass carries it) to which both beam frames are fixed
        span = mach.beams.span
        cart_node = rigid_node([span / 2.0, y0, 0.0])
        cart_body = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=cart_node, mass=mach.cart.mass, inertia=[mach.cart.mass * b * b / 4.0] * 3 + [0.0] * 3))
        for n_ref in beam_ref:
            ref = np.array(mbs.GetNodeParameter(n_ref, "referenceCoordinates")[:3]) - [span / 2.0, y0, 0.0]
            m_cb = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=cart_body, localPosition=ref.tolist()))
            mbs.AddObject(ii.ObjectJointGeneric(markerNumbers=[m_cb, mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=n_ref))], constrainedAxes=[1] * 6))
        if mach.cart.mass > 0:
            mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=cart_body)), loadVector=gvec))
        wheel_height = -min(fb.rail_z for fb in flex)  # the beams' bottom flange, on the frame rails
    else:
        from ..section import section_properties

        m_beam = mach.beams.material.rho * section_properties(mach.beams.section).area * mach.beams.span
        mass = 2.0 * m_beam + mach.cart.mass
        r = mach.beams.span
        inertia = mass * np.array([b * b / 4.0, r * r / 12.0, r * r / 12.0 + b * b / 4.0])
        cart_node = rigid_node([r / 2.0, y0, 0.0])
        cart_body = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=cart_node, mass=mass, inertia=list(inertia) + [0.0, 0.0, 0.0]))
        mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=cart_body)), loadVector=gvec))
        wheel_height = 0.0
    # 10-13 cart wheels: one under each beam end, on the frame rails along Y; normal (Z)
    # contact and flange guidance (X) like the trolley wheels, free rolling in Y
    cart_wheel_local = np.array([[sx * mach.beams.span / 2.0, sy * b / 2.0, wheel_height] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)])
    cart_contacts: list[int] = []
    for local in cart_wheel_local:
        m_w = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=cart_body, localPosition=local.tolist()))
        m_f = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground, localPosition=(local + [mach.beams.span / 2.0, y0, 0.0]).tolist()))
        cart_contacts.append(
            mbs.AddObject(
                ii.ObjectConnectorCartesianSpringDamper(
                    markerNumbers=[m_f, m_w],
                    stiffness=[mb.lateral_stiffness, 0.0, mb.contact_stiffness],
                    damping=[mb.lateral_damping, 0.0, mb.contact_damping],
                    visualization=ii.VObjectConnectorCartesianSpringDamper(show=False),
                )
            )
        )
    travel_dampers: list[int] = []
    if mach.damping.y > 0:
        m_cy = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=cart_node, coordinate=1))
        node_g = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_gy = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_g, coordinate=1))
        travel_dampers.append(mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_gy, m_cy], stiffness=0.0, damping=mach.damping.y)))

    # ---------------------------------------------------------------- trolley
    M = mach.trolley.mass
    J = mach.trolley.roll_inertia
    trolley_node = rigid_node([x0, y0, 0.0])
    trolley = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=trolley_node, mass=M, inertia=[J, J, J, 0.0, 0.0, 0.0]))
    mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=trolley)), loadVector=gvec))
    a = mb.wheelbase
    wheel_local = np.array([[-a / 2, -b / 2, 0.0], [a / 2, -b / 2, 0.0], [-a / 2, b / 2, 0.0], [a / 2, b / 2, 0.0]])
    wheel_beam = [0, 0, 1, 1]
    contacts: list[int] = []
    for k in range(4):
        m_w = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=trolley, localPosition=wheel_local[k].tolist()))
        xw = x0 + wheel_local[k, 0]
        if beams == "flexible":
            assert flex is not None
            fb = flex[wheel_beam[k]]
            nodes, w = fb.rail_weights(xw)
            m_r = mbs.AddMarker(ii.MarkerSuperElementPosition(bodyNumber=beam_objects[wheel_beam[k]], meshNodeNumbers=[int(n) for n in fb.marker_index(nodes)], weightingFactors=w.tolist(), visualization=ii.VMarkerSuperElementPosition(show=False)))
            rail_markers.append(m_r)
        else:
            r = mach.beams.span
            m_r = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=cart_body, localPosition=[xw - r / 2.0, wheel_local[k, 1], 0.0]))
            rail_rigid.append(m_r)
        contacts.append(
            mbs.AddObject(
                ii.ObjectConnectorCartesianSpringDamper(
                    markerNumbers=[m_r, m_w],
                    stiffness=[0.0, mb.lateral_stiffness, mb.contact_stiffness],
                    damping=[mach.damping.x / 4.0, mb.lateral_damping, mb.contact_damping],
                    visualization=ii.VObjectConnectorCartesianSpringDamper(show=False),
                )
            )
        )

    # 3-6 trolley wheels: solid steel discs on axles fixed in the trolley (their mass is part
    # of the trolley's M); each spin is a coordinate s = r * angle tied to the trolley's
    # travel by rolling without slip, so the drive also accelerates the wheels' inertia
    wheel_spin: list[int] = []
    wheel_mass = trolley_wheel_mass(scenario)
    if wheel_mass > 0.0:
        spin_inertia = 0.5 * wheel_mass * mb.trolley_wheel_radius**2
        m_tx = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=trolley_node, coordinate=0))
        for _ in range(4):
            n_s = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0], initialCoordinates=[0.0], initialCoordinates_t=[0.0]))
            Ms = exu.MatrixContainer()
            Ms.SetWithDenseMatrix(np.array([[spin_inertia / mb.trolley_wheel_radius**2]]), useDenseMatrix=True)
            mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[n_s], massMatrix=Ms))
            mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[m_tx, mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=n_s, coordinate=0))], visualization=ii.VObjectConnectorCoordinate(show=False)))
            wheel_spin.append(n_s)

    # ---------------------------------------------------------------- hopper
    m = mach.hopper.mass
    h = mach.trolley.suspension_offset
    l_static = mach.hopper.length
    k_s = mach.hopper.suspension_stiffness
    l0 = l_static - m * g / k_s if hanger == "spring" else l_static
    hopper_node = mbs.AddNode(ii.NodePoint(referenceCoordinates=[x0, y0, -h - l_static]))
    for axis in "xy":
        sloshing = sum(md.mass for md in slosh.modes if md.axis == axis) if slosh is not None else 0.0
        if sloshing >= m:
            raise ScenarioError("machine.hopper.mass", f"the {axis.upper()} sloshing masses of the concrete ({sloshing:.0f} kg) "
                                f"exceed the loaded hopper mass {m:g} kg; raise it or lower the fill")
    hopper = mbs.AddObject(ii.ObjectMassPoint(nodeNumber=hopper_node, mass=m))
    m_h = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=hopper, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=hopper)), loadVector=gvec))
    m_s = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=trolley, localPosition=[0.0, 0.0, -h]))
    if hanger == "spring":
        hanger_obj = mbs.AddObject(ii.ObjectConnectorSpringDamper(markerNumbers=[m_s, m_h], referenceLength=l0, stiffness=k_s, damping=mach.damping.l, visualization=ii.VObjectConnectorSpringDamper(show=False)))
    else:
        hanger_obj = mbs.AddObject(ii.ObjectConnectorDistance(markerNumbers=[m_s, m_h], distance=l_static, visualization=ii.VObjectConnectorDistance(show=False)))
    hopper_load = mbs.AddLoad(ii.LoadForceVector(markerNumber=m_h, loadVector=[0.0, 0.0, 0.0]))
    slosh_nodes = add_slosh_bodies(mbs, hopper_node, slosh, g) if slosh is not None else []

    model = SpreaderModel(
        scenario=scenario, SC=SC, mbs=mbs, beams=beams, hanger=hanger, flex=list(flex or []),
        beam_objects=beam_objects, beam_modal_nodes=beam_modal, beam_ref_nodes=beam_ref, cart_node=cart_node,
        trolley_node=trolley_node, hopper_node=hopper_node, wheel_local=wheel_local, wheel_beam=wheel_beam,
        rail_markers=rail_markers, rail_rigid_markers=rail_rigid, contacts=contacts, hanger_object=hanger_obj, cart_contacts=cart_contacts, wheel_spin_nodes=wheel_spin, wheel_mass=wheel_mass, travel_dampers=travel_dampers,
        hopper_load=hopper_load, suspension_marker=m_s, slosh_nodes=slosh_nodes,
    )  # fmt: skip

    # ---------------------------------------------------------------- drives
    if hold_trolley:
        m_tx = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=trolley_node, coordinate=0))
        node_g = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_g0 = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_g, coordinate=0))
        model.x_hold = mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[m_g0, m_tx]))
    # temporary springs that hold trolley X, cart Y and the hopper straight below its
    # suspension during the static solution only (zero force at the equilibrium)
    node_h = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    for node, coord in ((trolley_node, 0), (cart_node, 1), (hopper_node, 0), (hopper_node, 1)):
        m_a = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
        m_b = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_h, coordinate=coord))
        model.static_holds.append(mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_b, m_a], stiffness=1e7, damping=0.0, activeConnector=False)))
    for axis, d, node in (("x", scenario.drive.x, trolley_node), ("y", scenario.drive.y, cart_node)):
        if axis == "x" and hold_trolley:
            continue
        n_mot = _drive_motor_count(d, axis)
        if n_mot == 0:
            continue
        m_axis = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=0 if axis == "x" else 1))
        start = x0 if axis == "x" else y0
        for i in range(n_mot):
            model.motors.append(_add_motor(model, axis, i, n_mot, m_axis, start))
    return model


def _add_modal_superelement(mbs: Any, frame_node: int, modal_node: int, beam: FlexibleBeam, beta: float, gravity: list[float] | None) -> int:
    """One cart beam as a linear modal superelement in its support frame.

    A generic ODE2 object over the frame node's six coordinates and the beam's modal
    coordinates with constant matrices: the reference-configuration inertia
    (:meth:`~spreadsim.multibody.flexbody.FlexibleBeam.reference_inertia`), the reduced
    stiffness ``K`` and damping ``beta K`` on the modal block, and the beam's weight as a
    constant generalized force (``gravity`` None: none). Returns the object.
    """
    import exudyn as exu
    from exudyn import itemInterface as ii

    n = 6 + beam.n_q
    stiffness = np.zeros((n, n))
    stiffness[6:, 6:] = beam.K
    containers = []
    for matrix in (beam.reference_inertia(), stiffness, beta * stiffness):
        mc = exu.MatrixContainer()
        mc.SetWithDenseMatrix(matrix, useDenseMatrix=True)
        containers.append(mc)
    force = beam.reference_gravity(np.asarray(gravity)) if gravity is not None else np.zeros(n)
    return mbs.AddObject(
        ii.ObjectGenericODE2(nodeNumbers=[frame_node, modal_node], massMatrix=containers[0], stiffnessMatrix=containers[1],
                             dampingMatrix=containers[2], forceVector=force.tolist(), visualization=ii.VObjectGenericODE2(show=False))
    )


def _add_motor(model: SpreaderModel, axis: str, i: int, n_mot: int, m_axis: int, start: float) -> Motor:
    """One drive line; its coordinate is the pinion's travel along the rack ``s = r_p * angle`` [m]."""
    import exudyn as exu
    from exudyn import itemInterface as ii

    mbs = model.mbs
    mb = model.scenario.multibody
    inertia = mb.motor_inertia * mb.gear_ratio**2 + mb.pinion_inertia
    node = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0.0], initialCoordinates=[0.0], initialCoordinates_t=[0.0]))
    Mm = exu.MatrixContainer()
    Mm.SetWithDenseMatrix(np.array([[inertia / mb.pinion_radius**2]]), useDenseMatrix=True)
    mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[node], massMatrix=Mm))
    m_s = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
    half = 0.5 * mb.backlash
    if half > 0.0:
        data = mbs.AddNode(ii.NodeGenericData(initialCoordinates=[0.0, 0.0, 0.0], numberOfDataCoordinates=3))
        mesh = mbs.AddObject(
            ii.ObjectConnectorCoordinateSpringDamperExt(
                markerNumbers=[m_axis, m_s], nodeNumber=data, stiffness=0.0, damping=0.0,
                useLimitStops=True, limitStopsUpper=half, limitStopsLower=-half,
                limitStopsStiffness=mb.mesh_stiffness, limitStopsDamping=mb.mesh_damping,
                visualization=ii.VObjectConnectorCoordinateSpringDamperExt(show=False),
            )
        )  # fmt: skip
    else:
        mesh = mbs.AddObject(
            ii.ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[m_axis, m_s], stiffness=mb.mesh_stiffness, damping=mb.mesh_damping,
                visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False),
            )
        )
    load = mbs.AddLoad(ii.LoadCoordinate(markerNumber=m_s, load=0.0))
    # position/speed loop of the servo as a spring-damper to the moving set point (offset),
    # so that it enters the integrator's Jacobian; the set-point speed term is feedforward
    node_g = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_g = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_g, coordinate=0))
    pd = mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_g, m_s], stiffness=0.0, damping=0.0, visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False)))
    name = {"x": "trolley", "y": "cart_left" if i == 0 else "cart_right"}[axis]
    return Motor(name=name, axis=axis, node=node, load=load, mesh=mesh, pd=pd, inertia=inertia, share=1.0 / n_mot, start=start)


def add_slosh_bodies(mbs: Any, hopper_node: int, slosh: Any, gravity: float) -> list[int]:
    """Add the modes of an equivalent slosh model as bodies riding on the hopper node.

    Mode ``n`` (mass ``m_n``, circular frequency ``w_n``, damping ratio ``z_n``, along the
    hopper's X or Y, unit vector ``e``) is one coordinate ``x_n``: the displacement of its
    mass relative to the hopper. The concrete's kinetic energy in linear potential theory
    is ``m/2 |v_h|^2 + sum_n m_n (v_h . e x_n' + x_n'^2 / 2)`` with ``m`` the whole
    concrete, which stays in the hopper's own mass; each mode adds a generic ODE2 object
    over the hopper's three coordinates and ``x_n`` with the mass matrix
    ``m_n [[0, e], [e^T, 1]]``, stiffness ``m_n w_n^2`` and damping ``2 z_n w_n m_n`` on
    ``x_n``. Lagrange's equations are then the spring-mass model's
    ``x_n'' + 2 z_n w_n x_n' + w_n^2 x_n = -a.e`` and the load on the hopper
    ``-(m a + sum_n m_n x_n'' e)``, coupled both ways without co-simulation (positive
    definite while the sloshing masses along each axis stay below the hopper's mass).
    Returns the mode nodes.
    """
    import exudyn as exu
    from exudyn import itemInterface as ii

    nodes = []
    for md in slosh.modes:
        e = np.array([1.0, 0.0, 0.0]) if md.axis == "x" else np.array([0.0, 1.0, 0.0])
        omega = md.omega(gravity, slosh.fill_height)
        node = mbs.AddNode(ii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                              initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
        mass = np.zeros((4, 4))
        mass[:3, 3] = e
        mass[3, :3] = e
        mass[3, 3] = 1.0
        stiffness = np.zeros((4, 4))
        stiffness[3, 3] = omega**2
        damping = np.zeros((4, 4))
        damping[3, 3] = 2.0 * md.damping_ratio * omega
        containers = []
        for matrix in (mass, stiffness, damping):
            mc = exu.MatrixContainer()
            mc.SetWithDenseMatrix(md.mass * matrix, useDenseMatrix=True)
            containers.append(mc)
        mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[hopper_node, node], massMatrix=containers[0],
                                           stiffnessMatrix=containers[1], dampingMatrix=containers[2]))
        nodes.append(node)
    return nodes
