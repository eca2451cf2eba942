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

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from spreadsim.errors import SpreadsimError
from spreadsim.scenario import Drive, Scenario, ScenarioError
from spreadsim.section import trolley_wheel_mass

from .flexbody import FlexibleBeam

__all__ = ["SpreaderModel", "build_model", "unilateral_contact"]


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
    suspension_load: int = -1  #: force on the trolley's suspension point (the hanger's end of a load couple)
    hopper_force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sensors: dict[str, int] = field(default_factory=dict)
    x_hold: int = -1
    suspension_marker: int = -1
    static_holds: list[int] = field(default_factory=list)
    slosh_nodes: list[int] = field(
        default_factory=list
    )  #: one 1-coordinate node per slosh mode (its relative displacement)
    slosh_labels: list[str] = field(default_factory=list)  #: "x1", "x3", "y1", ...: axis and order of each mode
    _symbolic_laws: list[Any] = field(default_factory=list, repr=False)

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
                self.mbs.SetMarkerParameter(
                    marker, "localPosition", [float(xs[k]) - 0.5 * span, y, 0.0]
                )  # cart body origin at mid-span


def unilateral_contact(
    mbs: Any, t: Any, itemNumber: Any, displacement: Any, velocity: Any, stiffness: Any, damping: Any, offset: Any
) -> list[Any]:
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
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    parts = _Assembly(
        scenario=scenario,
        mbs=mbs,
        ground=mbs.AddObject(ii.ObjectGround()),
        gravity=[0.0, 0.0, -scenario.environment.gravity],
    )
    # the order of the parts fixes the order of the coordinates: keep it
    if beams == "flexible":
        assert flex is not None
        _add_flexible_beams(parts, flex, beam_gravity)
    else:
        _add_rigid_cart(parts)
    _add_cart_wheels(parts)
    _add_travel_resistance(parts)
    _add_trolley(parts, flex if beams == "flexible" else None)
    _add_trolley_wheel_spin(parts)
    _add_hopper(parts, hanger, slosh)
    model = SpreaderModel(
        scenario=scenario, SC=SC, mbs=mbs, beams=beams, hanger=hanger, flex=list(flex or []),
        beam_objects=parts.beam_objects, beam_modal_nodes=parts.beam_modal_nodes, beam_ref_nodes=parts.beam_frame_nodes,
        cart_node=parts.cart_node, trolley_node=parts.trolley_node, hopper_node=parts.hopper_node, wheel_local=parts.wheel_local,
        wheel_beam=list(WHEEL_BEAM), rail_markers=parts.rail_markers, rail_rigid_markers=parts.rail_rigid_markers,
        contacts=parts.contacts, hanger_object=parts.hanger_object, cart_contacts=parts.cart_contacts,
        wheel_spin_nodes=parts.wheel_spin_nodes, wheel_mass=parts.wheel_mass, travel_dampers=parts.travel_dampers,
        hopper_load=parts.hopper_load, suspension_load=parts.suspension_load, suspension_marker=parts.marker_suspension,
        slosh_nodes=parts.slosh_nodes,
        slosh_labels=[f"{md.axis}{md.order}" for md in slosh.modes] if slosh is not None else [],
    )  # fmt: skip
    _add_drives(model, hold_trolley)
    return model


#: beam (0 left, 1 right) under each of the four trolley wheels
WHEEL_BEAM = (0, 0, 1, 1)


@dataclass
class _Assembly:
    """What the part builders of :func:`build_model` have added so far (item numbers)."""

    scenario: Scenario
    mbs: Any
    ground: int
    gravity: list[float]
    beam_objects: list[int] = field(default_factory=list)
    beam_modal_nodes: list[int] = field(default_factory=list)
    beam_frame_nodes: list[int] = field(default_factory=list)
    cart_node: int = -1
    cart_body: int = -1
    cart_wheel_height: float = 0.0  # Z of the cart wheels in the cart body's frame [m]
    cart_contacts: list[int] = field(default_factory=list)
    travel_dampers: list[int] = field(default_factory=list)
    trolley_node: int = -1
    trolley_body: int = -1
    wheel_local: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))
    rail_markers: list[int] = field(default_factory=list)
    rail_rigid_markers: list[int] = field(default_factory=list)
    contacts: list[int] = field(default_factory=list)
    wheel_spin_nodes: list[int] = field(default_factory=list)
    wheel_mass: float = 0.0
    hopper_node: int = -1
    hanger_object: int = -1
    hopper_load: int = -1
    suspension_load: int = -1
    marker_suspension: int = -1
    slosh_nodes: list[int] = field(default_factory=list)

    def rigid_node(self, position: list[float]) -> int:
        """A rigid-body node (position and small Tait-Bryan angles) at rest at ``position``."""
        from exudyn import itemInterface as ii

        return self.mbs.AddNode(
            ii.NodeRigidBodyRxyz(referenceCoordinates=list(position) + [0.0, 0.0, 0.0], initialVelocities=[0.0] * 6)
        )

    def add_weight(self, body: int) -> None:
        """Gravity on ``body``'s mass."""
        from exudyn import itemInterface as ii

        self.mbs.AddLoad(
            ii.LoadMassProportional(
                markerNumber=self.mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body)), loadVector=self.gravity
            )
        )


def _add_flexible_beams(parts: _Assembly, flex: list[FlexibleBeam], beam_gravity: bool) -> None:
    """Parts 7, 8 (the cart beams, left and right) and 9 (the supporting beams: one rigid
    cart body at mid-span to which both beams' frames are fixed; its mass is
    ``machine.cart.mass``, 0 by default: the beams' own mass carries it)."""
    import exudyn as exu
    from exudyn import itemInterface as ii

    scenario, mbs = parts.scenario, parts.mbs
    mach = scenario.machine
    gauge, span = mach.beams.gauge, mach.beams.span
    y0 = scenario.initial.y
    ffrf = scenario.multibody.beam_formulation == "ffrf"
    for k, fb in enumerate(flex):
        y_rail = y0 + (-0.5 if k == 0 else 0.5) * gauge
        frame = parts.rigid_node([0.0, y_rail - fb.rail_y, -fb.rail_z])
        basis, ref_nodes = fb.marker_basis()
        modal = mbs.AddNode(
            ii.NodeGenericODE2(
                numberOfODE2Coordinates=fb.n_q,
                referenceCoordinates=[0.0] * fb.n_q,
                initialCoordinates=[0.0] * fb.n_q,
                initialCoordinates_t=[0.0] * fb.n_q,
            )
        )
        # the FFRF body gives the rail markers their kinematics in both formulations; as a
        # modal superelement its own terms are off (and its matrices empty) and a
        # constant-matrix object carries them
        own = 1.0 if ffrf else 0.0
        K = exu.MatrixContainer()
        K.SetWithDenseMatrix(own * fb.K, useDenseMatrix=False)
        Mm = exu.MatrixContainer()
        Mm.SetWithDenseMatrix(own * fb.M, useDenseMatrix=False)
        D = exu.MatrixContainer()
        D.SetWithDenseMatrix(own * fb.damping_beta(mach.beams.damping_ratio) * fb.K, useDenseMatrix=False)
        obj = mbs.AddObject(
            ii.ObjectFFRFreducedOrder(
                nodeNumbers=[frame, modal], stiffnessMatrixReduced=K, massMatrixReduced=Mm, dampingMatrixReduced=D,
                modeBasis=basis, referencePositions=ref_nodes.reshape(-1), computeFFRFterms=ffrf,
                **fb.ffrf_invariants(), visualization=ii.VObjectFFRFreducedOrder(show=False),
            )
        )  # fmt: skip
        if not ffrf:
            _add_modal_superelement(
                mbs,
                frame,
                modal,
                fb,
                fb.damping_beta(mach.beams.damping_ratio),
                parts.gravity if beam_gravity else None,
            )
        elif beam_gravity:
            parts.add_weight(obj)
        parts.beam_objects.append(obj)
        parts.beam_modal_nodes.append(modal)
        parts.beam_frame_nodes.append(frame)
    parts.cart_node = parts.rigid_node([span / 2.0, y0, 0.0])
    cart_mass = mach.cart.mass
    parts.cart_body = mbs.AddObject(
        ii.ObjectRigidBody(
            nodeNumber=parts.cart_node, mass=cart_mass, inertia=[cart_mass * gauge * gauge / 4.0] * 3 + [0.0] * 3
        )
    )
    for frame in parts.beam_frame_nodes:
        offset = np.array(mbs.GetNodeParameter(frame, "referenceCoordinates")[:3]) - [span / 2.0, y0, 0.0]
        marker_cart = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=parts.cart_body, localPosition=offset.tolist()))
        mbs.AddObject(
            ii.ObjectJointGeneric(
                markerNumbers=[marker_cart, mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=frame))],
                constrainedAxes=[1] * 6,
            )
        )
    if cart_mass > 0:
        parts.add_weight(parts.cart_body)
    parts.cart_wheel_height = -min(fb.rail_z for fb in flex)  # the beams' bottom flange, on the frame rails


def _add_rigid_cart(parts: _Assembly) -> None:
    """Parts 7-9 as one rigid cart body: both beams' steel plus ``machine.cart.mass``, the
    inertia of two slender beams ``gauge`` apart."""
    from exudyn import itemInterface as ii

    from spreadsim.section import beam_steel_mass

    mach = parts.scenario.machine
    gauge, span = mach.beams.gauge, mach.beams.span
    mass = 2.0 * beam_steel_mass(mach.beams) + mach.cart.mass
    inertia = mass * np.array([gauge * gauge / 4.0, span * span / 12.0, span * span / 12.0 + gauge * gauge / 4.0])
    parts.cart_node = parts.rigid_node([span / 2.0, parts.scenario.initial.y, 0.0])
    parts.cart_body = parts.mbs.AddObject(
        ii.ObjectRigidBody(nodeNumber=parts.cart_node, mass=mass, inertia=list(inertia) + [0.0, 0.0, 0.0])
    )
    parts.add_weight(parts.cart_body)
    parts.cart_wheel_height = 0.0


def _add_cart_wheels(parts: _Assembly) -> None:
    """Parts 10-13: one cart wheel under each beam end on the frame rails along Y; normal
    (Z) contact and flange guidance (X) like the trolley wheels, free rolling in Y."""
    from exudyn import itemInterface as ii

    scenario, mbs = parts.scenario, parts.mbs
    mb = scenario.multibody
    gauge, span = scenario.machine.beams.gauge, scenario.machine.beams.span
    corners = [[sx * span / 2.0, sy * gauge / 2.0, parts.cart_wheel_height] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]
    for local in np.array(corners):
        marker_wheel = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=parts.cart_body, localPosition=local.tolist()))
        marker_rail = mbs.AddMarker(
            ii.MarkerBodyPosition(
                bodyNumber=parts.ground, localPosition=(local + [span / 2.0, scenario.initial.y, 0.0]).tolist()
            )
        )
        parts.cart_contacts.append(
            mbs.AddObject(
                ii.ObjectConnectorCartesianSpringDamper(
                    markerNumbers=[marker_rail, marker_wheel],
                    stiffness=[mb.lateral_stiffness, 0.0, mb.contact_stiffness],
                    damping=[mb.lateral_damping, 0.0, mb.contact_damping],
                    visualization=ii.VObjectConnectorCartesianSpringDamper(show=False),
                )
            )
        )


def _add_travel_resistance(parts: _Assembly) -> None:
    """The cart's travel resistance ``machine.damping.y`` as a damper on its Y coordinate."""
    from exudyn import itemInterface as ii

    resistance = parts.scenario.machine.damping.y
    if resistance <= 0:
        return
    mbs = parts.mbs
    marker_cart_y = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=parts.cart_node, coordinate=1))
    fixed = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    marker_ground_y = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=fixed, coordinate=1))
    parts.travel_dampers.append(
        mbs.AddObject(
            ii.ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[marker_ground_y, marker_cart_y], stiffness=0.0, damping=resistance
            )
        )
    )


def _add_trolley(parts: _Assembly, flex: list[FlexibleBeam] | None) -> None:
    """Part 2 (the trolley frame, rigid) and the contacts of its four wheels on the rail
    lines of the beams under them (flexible beams: moving ``MarkerSuperElementPosition``
    rail points; rigid beams: moving points of the cart body)."""
    from exudyn import itemInterface as ii

    scenario, mbs = parts.scenario, parts.mbs
    mach, mb = scenario.machine, scenario.multibody
    x0, y0 = scenario.initial.x, scenario.initial.y
    inertia = mach.trolley.roll_inertia
    parts.trolley_node = parts.rigid_node([x0, y0, 0.0])
    parts.trolley_body = mbs.AddObject(
        ii.ObjectRigidBody(nodeNumber=parts.trolley_node, mass=mach.trolley.mass, inertia=[inertia] * 3 + [0.0] * 3)
    )
    parts.add_weight(parts.trolley_body)
    half_base, half_gauge = mb.wheelbase / 2.0, mach.beams.gauge / 2.0
    parts.wheel_local = np.array(
        [
            [-half_base, -half_gauge, 0.0],
            [half_base, -half_gauge, 0.0],
            [-half_base, half_gauge, 0.0],
            [half_base, half_gauge, 0.0],
        ]
    )
    for k, beam in enumerate(WHEEL_BEAM):
        marker_wheel = mbs.AddMarker(
            ii.MarkerBodyPosition(bodyNumber=parts.trolley_body, localPosition=parts.wheel_local[k].tolist())
        )
        x_wheel = x0 + parts.wheel_local[k, 0]
        if flex is not None:
            fb = flex[beam]
            nodes, weights = fb.rail_weights(x_wheel)
            marker_rail = mbs.AddMarker(
                ii.MarkerSuperElementPosition(
                    bodyNumber=parts.beam_objects[beam],
                    meshNodeNumbers=[int(n) for n in fb.marker_index(nodes)],
                    weightingFactors=weights.tolist(),
                    visualization=ii.VMarkerSuperElementPosition(show=False),
                )
            )
            parts.rail_markers.append(marker_rail)
        else:
            marker_rail = mbs.AddMarker(
                ii.MarkerBodyPosition(
                    bodyNumber=parts.cart_body,
                    localPosition=[x_wheel - mach.beams.span / 2.0, parts.wheel_local[k, 1], 0.0],
                )
            )
            parts.rail_rigid_markers.append(marker_rail)
        parts.contacts.append(
            mbs.AddObject(
                ii.ObjectConnectorCartesianSpringDamper(
                    markerNumbers=[marker_rail, marker_wheel],
                    stiffness=[0.0, mb.lateral_stiffness, mb.contact_stiffness],
                    damping=[mach.damping.x / 4.0, mb.lateral_damping, mb.contact_damping],
                    visualization=ii.VObjectConnectorCartesianSpringDamper(show=False),
                )
            )
        )


def _add_trolley_wheel_spin(parts: _Assembly) -> None:
    """Parts 3-6: the trolley wheels' spin. Solid steel discs on axles fixed in the trolley
    (their mass is part of the trolley's); each spin is a coordinate ``s = r * angle`` tied
    to the trolley's travel by rolling without slip, so the drive also accelerates the
    wheels' inertia."""
    import exudyn as exu
    from exudyn import itemInterface as ii

    mbs, mb = parts.mbs, parts.scenario.multibody
    parts.wheel_mass = trolley_wheel_mass(parts.scenario)
    if parts.wheel_mass <= 0.0:
        return
    spin_inertia = 0.5 * parts.wheel_mass * mb.trolley_wheel_radius**2
    marker_travel = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=parts.trolley_node, coordinate=0))
    for _ in range(4):
        spin = mbs.AddNode(
            ii.NodeGenericODE2(
                numberOfODE2Coordinates=1,
                referenceCoordinates=[0.0],
                initialCoordinates=[0.0],
                initialCoordinates_t=[0.0],
            )
        )
        mass = exu.MatrixContainer()
        mass.SetWithDenseMatrix(np.array([[spin_inertia / mb.trolley_wheel_radius**2]]), useDenseMatrix=True)
        mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[spin], massMatrix=mass))
        mbs.AddObject(
            ii.ObjectConnectorCoordinate(
                markerNumbers=[marker_travel, mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=spin, coordinate=0))],
                visualization=ii.VObjectConnectorCoordinate(show=False),
            )
        )
        parts.wheel_spin_nodes.append(spin)


def _add_hopper(parts: _Assembly, hanger: str, slosh: Any) -> None:
    """Part 1: the dispersing device, a particle of the loaded mass at its centroid, hung
    from the trolley's suspension point by the hanger (spring-damper or distance
    constraint), with the load input of the concrete and, with ``slosh``, the slosh modes
    as bodies on it."""
    from exudyn import itemInterface as ii

    scenario, mbs = parts.scenario, parts.mbs
    mach = scenario.machine
    mass = mach.hopper.mass
    offset = mach.trolley.suspension_offset
    length = mach.hopper.length
    stiffness = mach.hopper.suspension_stiffness
    gravity = scenario.environment.gravity
    free_length = length - mass * gravity / stiffness if hanger == "spring" else length
    parts.hopper_node = mbs.AddNode(
        ii.NodePoint(referenceCoordinates=[scenario.initial.x, scenario.initial.y, -offset - length])
    )
    for axis in "xy":
        sloshing = sum(md.mass for md in slosh.modes if md.axis == axis) if slosh is not None else 0.0
        if sloshing >= mass:
            raise ScenarioError(
                "machine.hopper.mass",
                f"the {axis.upper()} sloshing masses of the concrete ({sloshing:.0f} kg) "
                f"exceed the loaded hopper mass {mass:g} kg; raise it or lower the fill",
            )
    hopper = mbs.AddObject(ii.ObjectMassPoint(nodeNumber=parts.hopper_node, mass=mass))
    marker_hopper = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=hopper, localPosition=[0.0, 0.0, 0.0]))
    parts.add_weight(hopper)
    parts.marker_suspension = mbs.AddMarker(
        ii.MarkerBodyPosition(bodyNumber=parts.trolley_body, localPosition=[0.0, 0.0, -offset])
    )
    ends = [parts.marker_suspension, marker_hopper]
    if hanger == "spring":
        parts.hanger_object = mbs.AddObject(
            ii.ObjectConnectorSpringDamper(
                markerNumbers=ends,
                referenceLength=free_length,
                stiffness=stiffness,
                damping=mach.damping.l,
                visualization=ii.VObjectConnectorSpringDamper(show=False),
            )
        )
    else:
        parts.hanger_object = mbs.AddObject(
            ii.ObjectConnectorDistance(
                markerNumbers=ends, distance=length, visualization=ii.VObjectConnectorDistance(show=False)
            )
        )
    parts.hopper_load = mbs.AddLoad(ii.LoadForceVector(markerNumber=marker_hopper, loadVector=[0.0, 0.0, 0.0]))
    parts.suspension_load = mbs.AddLoad(
        ii.LoadForceVector(markerNumber=parts.marker_suspension, loadVector=[0.0, 0.0, 0.0])
    )
    parts.slosh_nodes = (
        add_slosh_bodies(mbs, parts.marker_suspension, parts.hopper_node, slosh, gravity, length)
        if slosh is not None
        else []
    )


def _add_drives(model: SpreaderModel, hold_trolley: bool) -> None:
    """Parts 15-20 (servo motors and gear shafts on the racks), the trolley hold of a
    "held" linearization, and the temporary springs that hold trolley X, cart Y and the
    hopper straight below its suspension during the static solution only (zero force at
    the equilibrium)."""
    from exudyn import itemInterface as ii

    mbs, scenario = model.mbs, model.scenario
    if hold_trolley:
        marker_travel = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=model.trolley_node, coordinate=0))
        fixed = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        marker_fixed = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=fixed, coordinate=0))
        model.x_hold = mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[marker_fixed, marker_travel]))
    anchor = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    for node, coord in ((model.trolley_node, 0), (model.cart_node, 1), (model.hopper_node, 0), (model.hopper_node, 1)):
        marker_held = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
        marker_anchor = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=anchor, coordinate=coord))
        model.static_holds.append(
            mbs.AddObject(
                ii.ObjectConnectorCoordinateSpringDamper(
                    markerNumbers=[marker_anchor, marker_held], stiffness=1e7, damping=0.0, activeConnector=False
                )
            )
        )
    for axis, d, node in (("x", scenario.drive.x, model.trolley_node), ("y", scenario.drive.y, model.cart_node)):
        if axis == "x" and hold_trolley:
            continue
        n_mot = _drive_motor_count(d, axis)
        if n_mot == 0:
            continue
        marker_axis = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=0 if axis == "x" else 1))
        start = scenario.initial.x if axis == "x" else scenario.initial.y
        for i in range(n_mot):
            model.motors.append(_add_motor(model, axis, i, n_mot, marker_axis, start))


def _add_modal_superelement(
    mbs: Any, frame_node: int, modal_node: int, beam: FlexibleBeam, beta: float, gravity: list[float] | None
) -> int:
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
        ii.ObjectGenericODE2(
            nodeNumbers=[frame_node, modal_node],
            massMatrix=containers[0],
            stiffnessMatrix=containers[1],
            dampingMatrix=containers[2],
            forceVector=force.tolist(),
            visualization=ii.VObjectGenericODE2(show=False),
        )
    )


def _add_motor(model: SpreaderModel, axis: str, i: int, n_mot: int, m_axis: int, start: float) -> Motor:
    """One drive line; its coordinate is the pinion's travel along the rack ``s = r_p * angle`` [m]."""
    import exudyn as exu
    from exudyn import itemInterface as ii

    mbs = model.mbs
    mb = model.scenario.multibody
    inertia = mb.motor_inertia * mb.gear_ratio**2 + mb.pinion_inertia
    node = mbs.AddNode(
        ii.NodeGenericODE2(
            numberOfODE2Coordinates=1, referenceCoordinates=[0.0], initialCoordinates=[0.0], initialCoordinates_t=[0.0]
        )
    )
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
                markerNumbers=[m_axis, m_s],
                stiffness=mb.mesh_stiffness,
                damping=mb.mesh_damping,
                visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False),
            )
        )
    load = mbs.AddLoad(ii.LoadCoordinate(markerNumber=m_s, load=0.0))
    # position/speed loop of the servo as a spring-damper to the moving set point (offset),
    # so that it enters the integrator's Jacobian; the set-point speed term is feedforward
    node_g = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_g = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_g, coordinate=0))
    pd = mbs.AddObject(
        ii.ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m_g, m_s],
            stiffness=0.0,
            damping=0.0,
            visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False),
        )
    )
    name = {"x": "trolley", "y": "cart_left" if i == 0 else "cart_right"}[axis]
    return Motor(
        name=name, axis=axis, node=node, load=load, mesh=mesh, pd=pd, inertia=inertia, share=1.0 / n_mot, start=start
    )


def slosh_body_rows(axis: str, length: float, height_above_centroid: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear kinematics of one slosh mode's mass in the frame of the hopper on its hanger.

    Over the coordinates ``(suspension point x, y, z, hopper x, y, z)`` returns the rows of

    * the hopper's tilt about the mode's axis, ``theta = (hopper_a - suspension_a) / L``;
    * the velocity of the mode's mass point along the hopper's axis: the point sits
      ``c = height_above_centroid`` above the centroid on the hanger line, so
      ``v = (1 - c/L) hopper_a' + (c/L) suspension_a'``.
    """
    L, c = float(length), float(height_above_centroid)
    k = 0 if axis == "x" else 1
    tilt, point = np.zeros(6), np.zeros(6)
    tilt[[k, 3 + k]] = [-1.0 / L, 1.0 / L]
    point[[k, 3 + k]] = [c / L, 1.0 - c / L]
    return tilt, point


def add_slosh_bodies(
    mbs: Any, suspension_marker: int, hopper_node: int, slosh: Any, gravity: float, length: float
) -> list[int]:
    """Add the modes of an equivalent slosh model as bodies in the frame of the hopper.

    The hopper hangs from one suspension point and tilts with its hanger (paper Fig. 3),
    so the concrete's modes live in the hopper's frame: mode ``n`` (mass ``m_n``,
    circular frequency ``w_n``, damping ratio ``z_n``, along the hopper's X or Y) is one
    coordinate ``x_n``, the displacement of its mass along the hopper's tilted floor; its
    mass point sits ``c_n = H_n - h/2`` above the hopper centroid (``H_n`` the mode's arm
    above the floor, :attr:`~spreadsim.slosh.equivalent.SloshMode.arm`; the centroid is
    the concrete's). With the rows of :func:`slosh_body_rows` (tilt ``theta`` and the
    point's velocity ``v``), the concrete adds

    * kinetic energy ``m_n (v . q') x_n' + m_n x_n'^2 / 2`` (the whole concrete stays in
      the hopper particle's mass), and once for the concrete its own rotational inertia
      ``I theta'^2 / 2`` (:meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.pitch_inertia`:
      in potential flow the liquid does not turn with the tank),
    * potential ``m_n g theta x_n + m_n w_n^2 x_n^2 / 2`` (the tilted floor: gravity pushes
      the mass down-slope) and damping ``2 z_n w_n m_n`` on ``x_n``,

    one generic ODE2 object per mode over the trolley node, the hopper node and ``x_n``
    with constant matrices (linear in the sway: the sway enters through ``cos theta``
    at second order, 1 % at 0.14 rad). Lagrange's equation of ``x_n`` is
    ``x_n'' + 2 z_n w_n x_n' + w_n^2 x_n = -(v'' + g theta)``: the effective lateral
    acceleration in the hopper frame, which vanishes at first order for a point pendulum's
    own swing at ``c_n = 0``; the reactions act on the hopper and, through the hanger, on
    the suspension point. Returns the mode nodes.
    """
    import exudyn as exu
    from exudyn import itemInterface as ii

    # a massless point node held on the trolley's suspension point: the modes' objects
    # couple to it and to the hopper node only (coupled to the trolley's rigid node directly,
    # exudyn's Newton iteration of generalized-alpha stalls)
    position = mbs.GetMarkerOutput(suspension_marker, exu.OutputVariableType.Position, exu.ConfigurationType.Reference)
    suspension = mbs.AddNode(ii.NodePoint(referenceCoordinates=[float(v) for v in position]))
    mbs.AddObject(
        ii.ObjectJointSpherical(
            markerNumbers=[suspension_marker, mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=suspension))],
            visualization=ii.VObjectJointSpherical(show=False),
        )
    )
    # the concrete's own rotational inertia (potential flow: it does not turn with the tank,
    # EquivalentSloshModel.pitch_inertia), turning with the hanger: I theta'^2 / 2 with
    # theta = (hopper - suspension) / L along each axis that sloshes
    inertia_x, inertia_y = slosh.pitch_inertia()
    rotation = np.zeros((6, 6))
    for k, inertia in ((0, inertia_y if any(md.axis == "x" for md in slosh.modes) else 0.0),
                       (1, inertia_x if any(md.axis == "y" for md in slosh.modes) else 0.0)):  # fmt: skip
        rotation[np.ix_([k, 3 + k], [k, 3 + k])] += inertia / length**2 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if np.any(rotation):
        mc = exu.MatrixContainer()
        mc.SetWithDenseMatrix(rotation, useDenseMatrix=True)
        mbs.AddObject(
            ii.ObjectGenericODE2(
                nodeNumbers=[suspension, hopper_node], massMatrix=mc, visualization=ii.VObjectGenericODE2(show=False)
            )
        )
    nodes = []
    for md in slosh.modes:
        omega = md.omega(gravity, slosh.fill_height)
        tilt, point = slosh_body_rows(md.axis, length, md.mass_height(slosh.fill_height) - 0.5 * slosh.fill_height)
        node = mbs.AddNode(
            ii.NodeGenericODE2(
                referenceCoordinates=[0.0],
                initialCoordinates=[0.0],
                initialCoordinates_t=[0.0],
                numberOfODE2Coordinates=1,
            )
        )
        mass = np.zeros((7, 7))
        mass[:6, 6] = mass[6, :6] = point
        mass[6, 6] = 1.0
        stiffness = np.zeros((7, 7))
        stiffness[:6, 6] = stiffness[6, :6] = gravity * tilt
        stiffness[6, 6] = omega**2
        damping = np.zeros((7, 7))
        damping[6, 6] = 2.0 * md.damping_ratio * omega
        containers = []
        for matrix in (mass, stiffness, damping):
            mc = exu.MatrixContainer()
            mc.SetWithDenseMatrix(md.mass * matrix, useDenseMatrix=True)
            containers.append(mc)
        mbs.AddObject(
            ii.ObjectGenericODE2(
                nodeNumbers=[suspension, hopper_node, node],
                massMatrix=containers[0],
                stiffnessMatrix=containers[1],
                dampingMatrix=containers[2],
                visualization=ii.VObjectGenericODE2(show=False),
            )
        )
        nodes.append(node)
    return nodes
