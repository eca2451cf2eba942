"""The multibody model as a co-simulation subsystem: its lifecycle from build to series.

:class:`MultibodySubsystem` owns one exudyn model: ``init`` (sensors, assembly, static
equilibrium, initial motion), ``step`` (generalized-alpha over whole time steps),
``outputs`` / ``sway_angles`` (the state a master reads), ``set_input`` (the hopper
force it sets), ``checkpoint`` / ``restore`` (iterated macro steps) and ``collect`` (the
sensor series as an :class:`xarray.Dataset`). The servo law applied before each step is
:mod:`spreadsim.multibody.drive`'s; the run summary is :mod:`spreadsim.multibody.results`'.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import xarray as xr

from spreadsim.errors import SimulationError
from spreadsim.motion.shapers import Shaper
from spreadsim.scenario import Scenario, scenario_hash

from .drive import drive_lines, given_shapers, install_loop_gains, motor_torque, update_drives
from .energy_sensors import EnergySensors, add_energy_sensors
from .flexbody import FlexibleBeam
from .model import build_model

__all__ = ["MultibodySubsystem", "SERIES_LONG_NAMES", "COORDINATE_INFO", "series_long_name"]


class MultibodySubsystem:
    """The spreader's multibody model as a co-simulation subsystem.

    Parameters
    ----------
    scenario
        Validated scenario.
    flex
        The two flexible beams (needed when ``multibody.beams = "flexible"``).
    hopper_force
        Optional ``f(t) -> (F_x, F_y, F_z)`` [N] on the hopper centroid, evaluated before
        each step (one-way loads); :meth:`set_input` overrides it during co-simulation.
    shapers
        The input shaper of each drive axis, designed by the caller
        (:func:`spreadsim.machine.shaping.drive_shapers`); None for a scenario whose moves
        are not shaped (:func:`~spreadsim.multibody.drive.given_shapers`).
    build
        Extra keyword arguments of :func:`~spreadsim.multibody.model.build_model`.
    """

    def __init__(
        self,
        scenario: Scenario,
        flex: list[FlexibleBeam] | None = None,
        hopper_force: Callable[[float], np.ndarray] | None = None,
        suspension_force: Callable[[float], np.ndarray] | None = None,
        *,
        shapers: Mapping[str, Shaper] | None = None,
        **build: Any,
    ) -> None:
        self.scenario = scenario
        self.model = build_model(scenario, flex, **build)
        self.hopper_force = hopper_force
        self.suspension_force = suspension_force
        self._input = np.zeros(3)
        self._input_suspension = np.zeros(3)
        self._use_input = False
        self._settings: Any = None
        self.t = 0.0
        self.wall_time = 0.0
        self.n_steps = 0
        #: the input shaper of each axis (:func:`~spreadsim.multibody.drive.given_shapers`)
        self.shapers = given_shapers(scenario, shapers)
        self._drive_lines = drive_lines(self.model, self.shapers)  # one per motor, as model.motors
        #: keep the sensor series of every :meth:`step` (macro-steps of a co-simulation),
        #: not only of the last; a :meth:`restore` drops those after the restored time
        self.accumulate = False
        self._series: list[dict[str, np.ndarray]] = []
        #: the sensors of the run's energy account (:mod:`spreadsim.multibody.energy`), added by :meth:`init`
        self.energy_sensors = EnergySensors()

    # ------------------------------------------------------------------ drives and loads (before each step)
    def motor_torque(self, motor_index: int, t: float, s: float, s_t: float) -> float:
        """Motor-shaft torque [N m] of one motor's controller at pinion travel ``s``, speed ``s_t``."""
        mb = self.scenario.multibody
        return motor_torque(self._drive_lines[motor_index], t, s, s_t, mb.pinion_radius, mb.gear_ratio)

    def _pre_step(self, mbs: Any, t: float) -> bool:
        """exudyn's pre-step hook: contacts, the servos' set points (:func:`~spreadsim.multibody.drive.update_drives`)
        and the hopper force for the step starting at ``t``."""
        self.model.update_contacts()
        update_drives(self.model.mbs, self._drive_lines, t)
        if self._use_input:
            force, at_suspension = self._input, self._input_suspension
        elif self.hopper_force is not None:
            force = np.asarray(self.hopper_force(t), dtype=float)
            at_suspension = (
                np.asarray(self.suspension_force(t), dtype=float) if self.suspension_force is not None else None
            )
        else:
            return True
        mbs.SetLoadParameter(self.model.hopper_load, "loadVector", [float(v) for v in force])
        if at_suspension is not None:
            mbs.SetLoadParameter(self.model.suspension_load, "loadVector", [float(v) for v in at_suspension])
        return True

    # ------------------------------------------------------------------ sensors
    def _add_sensors(self) -> None:
        import exudyn as exu
        from exudyn import itemInterface as ii

        mbs = self.model.mbs
        ov = exu.OutputVariableType

        def node(n: int, var: Any) -> int:
            return mbs.AddSensor(
                ii.SensorNode(nodeNumber=n, outputVariableType=var, storeInternal=True, writeToFile=False)
            )

        def obj(o: int, var: Any) -> int:
            return mbs.AddSensor(
                ii.SensorObject(objectNumber=o, outputVariableType=var, storeInternal=True, writeToFile=False)
            )

        m = self.model
        s = m.sensors
        for name, var in (("pos", ov.Position), ("vel", ov.Velocity), ("acc", ov.Acceleration)):
            s[f"trolley_{name}"] = node(m.trolley_node, var)
            s[f"hopper_{name}"] = node(m.hopper_node, var)
        s["trolley_rot"] = node(m.trolley_node, ov.Rotation)
        s["cart_pos"] = node(m.cart_node, ov.Position)
        s["cart_vel"] = node(m.cart_node, ov.Velocity)
        s["cart_acc"] = node(m.cart_node, ov.Acceleration)
        for k, n_mod in enumerate(m.beam_modal_nodes):
            s[f"beam{k}_q"] = node(n_mod, ov.Coordinates)
        for k, c in enumerate(m.contacts):
            s[f"contact{k}"] = obj(c, ov.Force)
        for k, c in enumerate(m.cart_contacts):
            s[f"cart_contact{k}"] = obj(c, ov.Force)
        for k, n_s in enumerate(m.wheel_spin_nodes):
            s[f"wheel_spin{k}"] = node(n_s, ov.Coordinates)
            s[f"wheel_spin{k}_t"] = node(n_s, ov.Coordinates_t)
        s["hanger"] = obj(m.hanger_object, ov.Force)
        for k, n_sl in enumerate(m.slosh_nodes):
            s[f"slosh{k}"] = node(n_sl, ov.Coordinates)
        for k, mot in enumerate(m.motors):
            s[f"motor{k}_s"] = node(mot.node, ov.Coordinates)
            s[f"motor{k}_s_t"] = node(mot.node, ov.Coordinates_t)
            s[f"motor{k}_mesh"] = obj(mot.mesh, ov.Force)
        self.energy_sensors = add_energy_sensors(m)  # the energy account of the run (summary checks)

    # ------------------------------------------------------------------ init / step / outputs
    def settings(self, t_end: float) -> Any:
        """exudyn simulation settings for a run to ``t_end`` with the scenario's step."""
        import exudyn as exu

        mb = self.scenario.multibody
        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ss.solution.sensors.writePeriod = self.scenario.simulation.output_dt
        ss.timeIntegration.verboseMode = 0
        ss.timeIntegration.generalizedAlpha.spectralRadius = mb.spectral_radius
        ss.timeIntegration.generalizedAlpha.computeInitialAccelerations = True
        ss.timeIntegration.newton.useModifiedNewton = True
        ss.timeIntegration.newton.relativeTolerance = 1e-6
        ss.timeIntegration.newton.absoluteTolerance = 1e-4
        ss.timeIntegration.endTime = t_end
        ss.timeIntegration.numberOfSteps = max(1, int(round(t_end / mb.time_step)))
        ss.show.computationTime = False
        ss.show.statistics = False
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        return ss

    def static_equilibrium(self) -> None:
        """Settle beams, contacts and hanger under gravity at the initial position."""
        import exudyn as exu

        mbs = self.model.mbs
        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ss.staticSolver.verboseMode = 0
        ss.staticSolver.numberOfLoadSteps = 1
        ss.staticSolver.newton.relativeTolerance = 1e-9
        ss.staticSolver.newton.absoluteTolerance = 1e-3
        ss.staticSolver.newton.maxIterations = 50
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        for o in self.model.static_holds:
            mbs.SetObjectParameter(o, "activeConnector", True)
        ref = np.array(mbs.GetNodeParameter(self.model.hopper_node, "referenceCoordinates"))
        ok = True
        for _ in range(8):  # re-aim the hopper holds at the (deflected) suspension point until they carry no force
            try:
                ok = mbs.SolveStatic(ss, updateInitialValues=True)
            except RuntimeError:
                ok = False
            if not ok:
                break
            target = (
                np.array(mbs.GetMarkerOutput(self.model.suspension_marker, exu.OutputVariableType.Position))[:2]
                - ref[:2]
            )
            moved = 0.0
            for o, value in zip(self.model.static_holds[2:4], target):
                moved = max(moved, abs(value - mbs.GetObjectParameter(o, "offset")))
                mbs.SetObjectParameter(o, "offset", float(value))
            if moved < 1e-12:
                break
        for o in self.model.static_holds:
            mbs.SetObjectParameter(o, "activeConnector", False)
        if not ok:
            raise SimulationError(
                "multibody: static equilibrium not found (check contact and hanger stiffness)",
                0.0,
                "static solver failed",
            )

    def init(self, settle: bool | None = None) -> None:
        """Assemble, find the static equilibrium (``initial.settle``), set initial speeds."""
        mbs = self.model.mbs
        self._add_sensors()
        mbs.Assemble()
        settle = self.scenario.initial.settle if settle is None else settle
        install_loop_gains(mbs, self._drive_lines)
        if settle:
            self.static_equilibrium()
        if self.scenario.multibody.unilateral_contact:
            self.model.make_contacts_unilateral()
        mbs.SetPreStepUserFunction(self._pre_step)
        ini = self.scenario.initial
        if any(v != 0.0 for v in (ini.theta_x, ini.theta_y, ini.x_dot, ini.theta_x_dot, ini.theta_y_dot, ini.l_offset)):
            self._apply_initial_motion()
        # the outputs read the current configuration: make it the initial state, speeds included,
        # before the first step (a master reads the hopper's and the sway's rates at t = 0)
        import exudyn as exu

        state = mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Initial)
        mbs.systemData.SetSystemState(state, configuration=exu.ConfigurationType.Current)
        self._settings = self.settings(self.scenario.simulation.t_end)
        self.t = 0.0

    def _apply_initial_motion(self) -> None:
        import exudyn as exu

        mbs = self.model.mbs
        ini = self.scenario.initial
        cfg = exu.ConfigurationType.Initial
        q = np.array(mbs.systemData.GetODE2Coordinates(configuration=cfg))
        v = np.array(mbs.systemData.GetODE2Coordinates_t(configuration=cfg))
        t_idx = np.array(mbs.systemData.GetNodeLTGODE2(self.model.trolley_node))
        h_idx = np.array(mbs.systemData.GetNodeLTGODE2(self.model.hopper_node))
        h = self.scenario.machine.trolley.suspension_offset
        l = self.scenario.machine.hopper.length + ini.l_offset
        tx, ty = ini.theta_x, ini.theta_y
        ref_t = np.array(mbs.GetNodeParameter(self.model.trolley_node, "referenceCoordinates"))[:3]
        ref_h = np.array(mbs.GetNodeParameter(self.model.hopper_node, "referenceCoordinates"))
        susp = ref_t + q[t_idx[:3]] + np.array([0.0, 0.0, -h])
        direction = np.array([math.sin(tx) * math.cos(ty), math.sin(ty), -math.cos(tx) * math.cos(ty)])
        q[h_idx] = susp + l * direction - ref_h
        v[t_idx[0]] = ini.x_dot
        d_tx = np.array([math.cos(tx) * math.cos(ty), 0.0, math.sin(tx) * math.cos(ty)])
        d_ty = np.array([-math.sin(tx) * math.sin(ty), math.cos(ty), math.cos(tx) * math.sin(ty)])
        v[h_idx] = np.array([ini.x_dot, 0.0, 0.0]) + l * (d_tx * ini.theta_x_dot + d_ty * ini.theta_y_dot)
        mbs.systemData.SetODE2Coordinates(q.tolist(), configuration=cfg)
        mbs.systemData.SetODE2Coordinates_t(v.tolist(), configuration=cfg)

    @property
    def input_held(self) -> bool:
        """Whether the hopper force is one value held over each :meth:`step` call (:meth:`set_input`,
        co-simulation) rather than the ``hopper_force`` function evaluated at every time step."""
        return self._use_input

    def set_input(self, force: np.ndarray, suspension_force: np.ndarray | None = None) -> None:
        """Hopper force [N] (F_x, F_y, F_z) held over the next macro step (co-simulation),
        and ``suspension_force`` on the trolley's suspension point (the other end of a couple
        through the hanger; None: none)."""
        self._input = np.asarray(force, dtype=float).copy()
        self._input_suspension = np.zeros(3) if suspension_force is None else np.asarray(suspension_force, float).copy()
        self._use_input = True

    def _step_parameters(self) -> list[tuple[str, Any, str, Any]]:
        """The values the pre-step sets (servo set points, drive and hopper loads, rail points)
        as they are now: ``(kind, item, parameter, value)``."""
        mbs, m = self.model.mbs, self.model
        items = [("object", mot.pd, name) for mot in m.motors for name in ("activeConnector", "offset")]
        items += [("load", mot.load, "load") for mot in m.motors] + [("load", m.hopper_load, "loadVector")]
        items += [("load", m.suspension_load, "loadVector")] if int(m.suspension_load) >= 0 else []
        items += [("marker", mk, name) for mk in m.rail_markers for name in ("meshNodeNumbers", "weightingFactors")]
        items += [("marker", mk, "localPosition") for mk in m.rail_rigid_markers]
        get = {"object": mbs.GetObjectParameter, "load": mbs.GetLoadParameter, "marker": mbs.GetMarkerParameter}
        return [(kind, item, name, copy.deepcopy(get[kind](item, name))) for kind, item, name in items]

    def checkpoint(self) -> tuple[float, Any, list[tuple[str, Any, str, Any]]]:
        """State at the current time, for :meth:`restore` (iterated macro steps): the system
        state and what the last pre-step set, with which the integrator restarts."""
        import exudyn as exu

        state = self.model.mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Initial)
        return self.t, state, self._step_parameters()

    def restore(self, saved: tuple[float, Any, list[tuple[str, Any, str, Any]]]) -> None:
        """Go back to a state saved by :meth:`checkpoint`.

        The set points and loads of the checkpoint come back too: the integrator's restart
        computes its initial accelerations with them before the next pre-step, and a macro
        step repeated from the later pass's set points would not be the same step."""
        import exudyn as exu

        mbs = self.model.mbs
        self.t = saved[0]
        mbs.systemData.SetSystemState(saved[1], configuration=exu.ConfigurationType.Initial)
        put = {"object": mbs.SetObjectParameter, "load": mbs.SetLoadParameter, "marker": mbs.SetMarkerParameter}
        for kind, item, name, value in saved[2]:
            put[kind](item, name, value)
        if hasattr(self.model, "_rail_intervals"):  # the rail markers' station cache: rewritten at the next pre-step
            self.model._rail_intervals = [-1] * len(self.model._rail_intervals)
        while (
            self._series and self._series[-1]["trolley_pos"][-1, 0] > self.t + 1e-12
        ):  # only the newest chunks can lie ahead
            chunk = self._series.pop()
            rows = chunk["trolley_pos"][:, 0] <= self.t + 1e-12
            if np.any(rows):
                self._series.append({name: a[rows] for name, a in chunk.items()})
                break

    def step(self, dt: float) -> None:
        """Advance by ``dt`` (rounded to whole ``multibody.time_step`` steps) with generalized-alpha.

        Raises
        ------
        SimulationError
            If Newton's method does not converge.
        """
        import exudyn as exu

        mbs = self.model.mbs
        h = self.scenario.multibody.time_step
        n = max(1, int(round(dt / h)))
        ss = self._settings
        ss.timeIntegration.startTime = self.t
        ss.timeIntegration.endTime = self.t + n * h
        ss.timeIntegration.numberOfSteps = n
        start = time.perf_counter()
        try:
            ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        except RuntimeError as exc:  # exudyn raises on Newton failure with its own message
            ok = False
            reason = str(exc).splitlines()[0] if str(exc) else "solver error"
        else:
            reason = "Newton iteration did not converge"
        self.wall_time += time.perf_counter() - start
        if not ok:
            raise SimulationError(
                f"multibody: integration failed between t = {self.t:.6g} s and {self.t + n * h:.6g} s: {reason}",
                self.t,
                "failed",
            )
        state = mbs.systemData.GetSystemState(configuration=exu.ConfigurationType.Current)
        mbs.systemData.SetSystemState(state, configuration=exu.ConfigurationType.Initial)
        if self.accumulate:
            self._keep_series()
        self.t += n * h
        self.n_steps += n

    def _keep_series(self) -> None:
        """Append this step's sensor rows (after the last kept time) to the series."""
        mbs = self.model.mbs
        chunk = {name: np.asarray(mbs.GetSensorStoredData(i)) for name, i in self.model.sensors.items()}
        last = self._series[-1]["trolley_pos"][-1, 0] if self._series else -np.inf
        keep = chunk["trolley_pos"][:, 0] > last + 1e-12
        if np.any(keep):
            self._series.append({name: a[keep] for name, a in chunk.items()})

    def sway_angles(self) -> tuple[float, float]:
        """Sway of the hopper on its hanger now: ``(theta_x, theta_y)`` [rad], from the
        suspension point to the hopper centroid (theta_x about Y, theta_y about -X)."""
        import exudyn as exu

        mbs = self.model.mbs
        s = np.array(mbs.GetMarkerOutput(self.model.suspension_marker, exu.OutputVariableType.Position))
        p = np.array(mbs.GetNodeOutput(self.model.hopper_node, exu.OutputVariableType.Position))
        d = p - s
        return math.atan2(d[0], -d[2]), math.asin(max(-1.0, min(1.0, d[1] / max(np.linalg.norm(d), 1e-12))))

    def sway_rates(self) -> tuple[float, float]:
        """Rates of :meth:`sway_angles` now [rad/s], from the velocities of the hopper centroid
        and the suspension point (small-angle: the lateral relative velocity over the hanger's length)."""
        import exudyn as exu

        mbs = self.model.mbs
        ov = exu.OutputVariableType
        d = np.array(mbs.GetNodeOutput(self.model.hopper_node, ov.Position)) - np.array(
            mbs.GetMarkerOutput(self.model.suspension_marker, ov.Position)
        )
        dv = np.array(mbs.GetNodeOutput(self.model.hopper_node, ov.Velocity)) - np.array(
            mbs.GetMarkerOutput(self.model.suspension_marker, ov.Velocity)
        )
        # theta_x = atan2(dx, -dz), theta_y = asin(dy / |d|)
        rate_x = (dv[0] * -d[2] - d[0] * -dv[2]) / (d[0] ** 2 + d[2] ** 2)
        n = float(np.linalg.norm(d))
        rate_y = (dv[1] / n - d[1] * float(d @ dv) / n**3) / max(math.sqrt(max(1.0 - (d[1] / n) ** 2, 0.0)), 1e-12)
        return float(rate_x), float(rate_y)

    def outputs(self) -> dict[str, np.ndarray]:
        """Hopper position, velocity, acceleration [m, m/s, m/s²] now; ``beam_q``: the
        flexible beams' reduced coordinates."""
        import exudyn as exu

        mbs = self.model.mbs
        ov = exu.OutputVariableType
        n = self.model.hopper_node
        out = {
            "hopper_position": np.array(mbs.GetNodeOutput(n, ov.Position)),
            "hopper_velocity": np.array(mbs.GetNodeOutput(n, ov.Velocity)),
            "hopper_acceleration": np.array(mbs.GetNodeOutput(n, ov.Acceleration)),
        }
        if self.model.beam_modal_nodes:
            out["beam_q"] = [np.array(mbs.GetNodeOutput(k, ov.Coordinates)) for k in self.model.beam_modal_nodes]
        return out

    # ------------------------------------------------------------------ results
    def _sensor(self, name: str) -> np.ndarray:
        """Stored data ``[t, values…]`` of sensor ``name``: of the last :meth:`step`, or of all with :attr:`accumulate`."""
        if self._series:
            return np.concatenate([chunk[name] for chunk in self._series])
        return np.asarray(self.model.mbs.GetSensorStoredData(self.model.sensors[name]))

    def _body_series(self) -> dict[str, tuple[Any, np.ndarray, str]]:
        """Trolley and hopper centroid motion, trolley angles, cart position and bounce."""
        m, get = self.model, self._sensor
        data: dict[str, tuple[Any, np.ndarray, str]] = {}
        for part in ("trolley", "hopper"):
            for kind, unit in (("pos", "m"), ("vel", "m/s"), ("acc", "m/s^2")):
                arr = get(f"{part}_{kind}")[:, 1:4]
                label = {"pos": "", "vel": "_dot", "acc": "_ddot"}[kind]
                for i, c in enumerate("xyz"):
                    data[f"{part}_{c}{label}"] = (("t",), arr[:, i], unit)
        rot = get("trolley_rot")[:, 1:4]
        for i, c in enumerate(("roll", "pitch", "yaw")):
            data[f"trolley_{c}"] = (("t",), rot[:, i], "rad")
        cart = get("cart_pos")[:, 1:4]
        ref_y = float(m.mbs.GetNodeParameter(m.cart_node, "referenceCoordinates")[1])
        data["cart_y"] = (("t",), self.scenario.initial.y + cart[:, 1] - ref_y, "m")  # cart position on the frame rails
        data["cart_y_dot"] = (("t",), get("cart_vel")[:, 2], "m/s")
        data["cart_y_ddot"] = (("t",), get("cart_acc")[:, 2], "m/s^2")
        ref_z = float(m.mbs.GetNodeParameter(m.cart_node, "referenceCoordinates")[2])
        data["cart_z"] = (("t",), cart[:, 2] - ref_z, "m")  # bounce of the cart on its wheels
        return data

    def _sway_series(self, body: dict[str, tuple[Any, np.ndarray, str]]) -> dict[str, tuple[Any, np.ndarray, str]]:
        """Hanger length and the hopper's sway from the suspension point (angles and offsets)."""
        h = self.scenario.machine.trolley.suspension_offset
        roll, pitch = body["trolley_roll"][1], body["trolley_pitch"][1]
        # suspension point: trolley centroid + R(angles) (0, 0, -h), small-angle rotation is exact enough here
        sx = body["trolley_x"][1] - h * np.sin(pitch)
        sy = body["trolley_y"][1] + h * np.sin(roll)
        sz = body["trolley_z"][1] - h * np.cos(roll) * np.cos(pitch)
        dx, dy, dz = body["hopper_x"][1] - sx, body["hopper_y"][1] - sy, body["hopper_z"][1] - sz
        length = np.sqrt(dx * dx + dy * dy + dz * dz)
        return {
            "hanger_length": (("t",), length, "m"),
            "theta_x": (("t",), np.arctan2(dx, -dz), "rad"),
            "theta_y": (("t",), np.arcsin(np.clip(dy / length, -1, 1)), "rad"),
            "sway_x": (("t",), dx, "m"),
            "sway_y": (("t",), dy, "m"),
        }

    def _contact_series(self) -> dict[str, tuple[Any, np.ndarray, str]]:
        """Wheel forces of the trolley and the cart, hanger force, trolley wheel spin."""
        m, get = self.model, self._sensor
        wheel = np.stack([get(f"contact{k}")[:, 1:4] for k in range(4)], axis=1)  # (n_t, 4, 3)
        cart_wheel = np.stack([get(f"cart_contact{k}")[:, 1:4] for k in range(len(m.cart_contacts))], axis=1)
        data: dict[str, tuple[Any, np.ndarray, str]] = {
            "wheel_force_z": (("t", "wheel"), -wheel[:, :, 2], "N"),
            "wheel_force_y": (("t", "wheel"), -wheel[:, :, 1], "N"),
            "cart_wheel_force_z": (("t", "cart_wheel"), -cart_wheel[:, :, 2], "N"),
            "cart_wheel_force_x": (("t", "cart_wheel"), -cart_wheel[:, :, 0], "N"),
            "hanger_force": (("t",), get("hanger")[:, 1], "N"),
        }
        if m.wheel_spin_nodes:
            r_w = self.scenario.multibody.trolley_wheel_radius
            data["wheel_angle"] = (
                ("t", "wheel"),
                np.stack([get(f"wheel_spin{k}")[:, 1] for k in range(4)], axis=1) / r_w,
                "rad",
            )
            data["wheel_speed"] = (
                ("t", "wheel"),
                np.stack([get(f"wheel_spin{k}_t")[:, 1] for k in range(4)], axis=1) / r_w,
                "rad/s",
            )
        return data

    def _motor_series(self, t: np.ndarray) -> dict[str, tuple[Any, np.ndarray, str]]:
        """Speed, torque, rack force and pinion position of every drive motor."""
        m, mb, get = self.model, self.scenario.multibody, self._sensor
        phi = np.stack([get(f"motor{k}_s")[:, 1] for k in range(len(m.motors))], axis=1)
        phi_t = np.stack([get(f"motor{k}_s_t")[:, 1] for k in range(len(m.motors))], axis=1)
        mesh = np.stack([get(f"motor{k}_mesh")[:, 1] for k in range(len(m.motors))], axis=1)
        torque = np.array(
            [
                [self.motor_torque(k, float(tt), phi[i, k], phi_t[i, k]) for k in range(len(m.motors))]
                for i, tt in enumerate(t)
            ]
        )
        return {
            "motor_speed": (("t", "motor"), phi_t / mb.pinion_radius * mb.gear_ratio, "rad/s"),
            "motor_torque": (("t", "motor"), torque, "N m"),
            "rack_force": (("t", "motor"), mesh, "N"),
            "motor_axis_position": (("t", "motor"), np.array([mot.start for mot in m.motors]) + phi, "m"),
        }

    def _beam_series(self) -> tuple[dict[str, tuple[Any, np.ndarray, str]], dict[str, Any]]:
        """Rail deflection at the stations and the reduced coordinates of both flexible beams, with their coordinates."""
        m = self.model
        q = [self._sensor(f"beam{k}_q")[:, 1:] for k in range(2)]
        uz = np.stack([m.flex[k].rail_uz(q[k]) for k in range(2)], axis=1)  # (n_t, 2, n_st)
        data: dict[str, tuple[Any, np.ndarray, str]] = {"rail_deflection": (("t", "beam", "station_x"), uz, "m")}
        coords: dict[str, Any] = {"station_x": m.flex[0].rail_x, "beam": ["left", "right"]}
        for k in range(2):
            coords[f"q{k}"] = list(m.flex[k].labels)
            data[f"beam{k}_q"] = (("t", f"q{k}"), q[k], "")
        return data, coords

    def collect(self) -> xr.Dataset:
        """Time series from the sensors (sampled at ``simulation.output_dt``): of the last
        :meth:`step` call, or of all of them with :attr:`accumulate`."""
        m = self.model
        t = self._sensor("trolley_pos")[:, 0]
        data = self._body_series()
        data.update(self._sway_series(data))
        data.update(self._contact_series())
        coords: dict[str, Any] = {
            "t": t,
            "wheel": ["left_rear", "left_front", "right_rear", "right_front"],
            "cart_wheel": ["left_beam_start", "right_beam_start", "left_beam_end", "right_beam_end"],
        }
        if m.motors:
            coords["motor"] = [mot.name for mot in m.motors]
            data.update(self._motor_series(t))
        if m.slosh_nodes:
            coords["slosh_mode"] = list(m.slosh_labels)
            data["slosh_displacement"] = (
                ("t", "slosh_mode"),
                np.stack([self._sensor(f"slosh{k}")[:, 1] for k in range(len(m.slosh_nodes))], axis=1),
                "m",
            )
        if m.beams == "flexible":
            beam_data, beam_coords = self._beam_series()
            data.update(beam_data)
            coords.update(beam_coords)
        ds = xr.Dataset(
            {
                k: xr.Variable(dims, v, attrs={"units": u or "1", "long_name": series_long_name(k)})
                for k, (dims, v, u) in data.items()
            },
            coords=coords,
        )
        for name, (long_name, units) in COORDINATE_INFO.items():
            if name in ds.coords:
                ds[name].attrs.update(long_name=long_name, units=units)
        for k in range(len(m.flex) if m.beams == "flexible" else 0):
            ds[f"q{k}"].attrs.update(
                long_name=f"basis vector of the {('left', 'right')[k]} beam's reduced coordinates", units="1"
            )
            ds[f"beam{k}_q"].attrs["comment"] = (
                "amplitudes of the basis vectors of the modal file (cb_shapes in m): dimensionless"
            )
        ds.attrs.update(scenario_name=self.scenario.name, scenario_hash=scenario_hash(self.scenario))
        return ds


#: long names of the sensor series of :meth:`MultibodySubsystem.collect` (``<part>_<c>[_dot|_ddot]`` are composed)
SERIES_LONG_NAMES = {
    "trolley_roll": "trolley roll angle (about X)", "trolley_pitch": "trolley pitch angle (about Y)",
    "trolley_yaw": "trolley yaw angle (about Z)", "cart_y": "cart position on the frame rails",
    "cart_y_dot": "cart velocity along Y", "cart_y_ddot": "cart acceleration along Y", "cart_z": "bounce of the cart on its wheels",
    "hanger_length": "suspension point to hopper centroid distance", "theta_x": "sway angle in the XZ plane",
    "theta_y": "sway angle out of the XZ plane", "sway_x": "hopper centroid offset from the suspension point along X",
    "sway_y": "hopper centroid offset from the suspension point along Y",
    "wheel_force_z": "normal force of each trolley wheel on its rail",
    "wheel_force_y": "lateral force of each trolley wheel on its rail",
    "cart_wheel_force_z": "normal force of each cart wheel on its rail",
    "cart_wheel_force_x": "lateral force of each cart wheel on its rail",
    "hanger_force": "force in the hanger", "wheel_angle": "rotation angle of each trolley wheel",
    "wheel_speed": "angular speed of each trolley wheel", "motor_speed": "motor shaft speed", "motor_torque": "motor torque",
    "rack_force": "rack and pinion mesh force", "motor_axis_position": "position of each motor's pinion along its axis",
    "rail_deflection": "vertical deflection of the rail line", "beam0_q": "reduced coordinates of the left beam",
    "beam1_q": "reduced coordinates of the right beam",
    "slosh_displacement": "displacement of each slosh mode's mass along the tilted hopper floor, relative to the hopper",
}  # fmt: skip

#: long name and unit of the coordinates of :meth:`MultibodySubsystem.collect`
COORDINATE_INFO = {
    "t": ("time", "s"),
    "wheel": ("trolley wheel", "1"),
    "cart_wheel": ("cart wheel", "1"),
    "motor": ("drive motor", "1"),
    "station_x": ("station along the beam from its start", "m"),
    "beam": ("cart beam", "1"),
    "slosh_mode": ("equivalent slosh mode (axis and order)", "1"),
}


def series_long_name(name: str) -> str:
    """Long name of a multibody sensor series ("" for an unknown one)."""
    if name in SERIES_LONG_NAMES:
        return SERIES_LONG_NAMES[name]
    part, _, rest = name.partition("_")
    axis, _, deriv = rest.partition("_")
    if part in ("trolley", "hopper") and axis in ("x", "y", "z") and deriv in ("", "dot", "ddot"):
        kind = {"": "position", "dot": "velocity", "ddot": "acceleration"}[deriv]
        return f"{part} centroid {kind} {axis.upper()}"
    return ""
