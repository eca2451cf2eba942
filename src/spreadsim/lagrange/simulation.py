"""Time integration of the analytic models: ``simulate(model, scenario) -> SimulationResults``.

The model (symbolic → compiled, :mod:`spreadsim.codegen`), the solver (the compiled
Dormand–Prince kernel) and the result (:class:`SimulationResults`, an xarray Dataset
plus a summary) are separate; this module only assembles the numeric inputs from a
scenario, calls the kernel and packs its output.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from spreadsim.codegen.numba_backend import compiled_model
from spreadsim.errors import SimulationError
from spreadsim.motion.moves import move_duration
from spreadsim.motion.moves import move_end_time as _move_end_time
from spreadsim.motion.profile import MAX_IMPULSES, jerk_time, move_corners, move_phases
from spreadsim.motion.shapers import UNSHAPED, Shaper
from spreadsim.records import Check
from spreadsim.results import csv_column, provenance, write_csv, write_netcdf, write_summary
from spreadsim.scenario import Drive, Scenario, ScenarioError
from spreadsim.summaries import SimulationSummary
from spreadsim.symbolic.models import MODELS, build_model, parameter_values

from .checks import run_checks
from .drive import feed_masses, loop_gains
from .energy import energy_grid, lagrange_energy_balance
from .inputs import NumericInputs
from .shaping import drive_shapers

__all__ = [
    "SimulationResults",
    "SimulationSummary",
    "NumericInputs",
    "numeric_inputs",
    "simulate",
    "simulate_batch",
    "move_end_time",
    "move_duration",
    "check_move_ends",
    "simulation_metrics",
    "STATUS_TEXT",
    "ENERGY_DRIFT_LIMIT",
]

#: what each status code of the compiled kernel (:mod:`spreadsim.codegen.kernel_template`) means
STATUS_TEXT = {
    0: "success",
    2: "left the allowed travel range (wheels too close to a beam support or cart off its rails)",
    3: "state became non-finite",
    4: "step limit (simulation.max_steps) reached",
    5: "step size underflow (the equations became too stiff or singular)",
}

_UNITS = {
    "x": "m", "y": "m", "l": "m", "theta_x": "rad", "theta_y": "rad", "z": "m", "theta_M": "rad",
    "x_dot": "m/s", "y_dot": "m/s", "l_dot": "m/s", "theta_x_dot": "rad/s", "theta_y_dot": "rad/s",
    "z_dot": "m/s", "theta_M_dot": "rad/s", "f_x": "N", "f_y": "N", "F_hx": "N", "F_hy": "N", "F_hz": "N",
    "hopper_ax": "m/s^2", "hopper_ay": "m/s^2", "hopper_az": "m/s^2",
    "kinetic_energy": "J", "potential_energy": "J", "hopper_x": "m", "hopper_y": "m", "hopper_z": "m",
    "beam_stiffness": "N/m", "deflection_left": "m", "deflection_right": "m",
}  # fmt: skip

#: CF long names of the time series (``timeseries.nc``)
_LONG_NAMES = {
    "x": "trolley position along the beams from the left support", "y": "cart position along the frame rails",
    "l": "suspension point to hopper centroid distance", "theta_x": "sway angle in the XZ plane",
    "theta_y": "sway angle out of the XZ plane", "z": "vertical displacement of the trolley centroid (beam deflection, up +)",
    "theta_M": "roll of the trolley about X",
    "f_x": "drive force on the trolley along X", "f_y": "drive force on the cart along Y",
    "F_hx": "concrete load on the hopper along X", "F_hy": "concrete load on the hopper along Y",
    "F_hz": "concrete load on the hopper along Z", "kinetic_energy": "kinetic energy", "potential_energy": "potential energy",
    "hopper_x": "hopper centroid position X", "hopper_y": "hopper centroid position Y", "hopper_z": "hopper centroid position Z",
    "hopper_ax": "hopper centroid acceleration X", "hopper_ay": "hopper centroid acceleration Y",
    "hopper_az": "hopper centroid acceleration Z",
    "beam_stiffness": "contact stiffness of the beams under the trolley", "deflection_left": "beam deflection under the left wheel line",
    "deflection_right": "beam deflection under the right wheel line",
}  # fmt: skip


def _long_name(name: str) -> str:
    """Long name of a series (a rate ``<q>_dot`` is named after its coordinate; "" if unknown)."""
    if name.endswith("_dot") and name[:-4] in _LONG_NAMES:
        return f"rate of {_LONG_NAMES[name[:-4]]}"
    return _LONG_NAMES.get(name, "")


_N_DRIVE = 16 + 2 * MAX_IMPULSES  # see the kernel's drive rows


def check_move_ends(
    scenario: Scenario, shapers: dict[str, Shaper] | None = None, axes: tuple[str, ...] = ("x", "y")
) -> None:
    """Refuse a velocity move of a drive of ``axes`` that does not end before
    ``simulation.t_end``: a run that stops during the move (or before it starts) has no
    residual sway to report and its numbers describe a move that never happened.

    The refusal names what makes the move end late, the largest part of its end time: the
    start (``drive.<axis>.start_time``), the jerk limit's acceleration ramps ``a_max /
    j_max`` (``drive.<axis>.j_max``), the shaper's impulses (``drive.<axis>.shaper``) or
    the plain move itself (``simulation.t_end``).

    Parameters
    ----------
    scenario
        The scenario.
    shapers
        The shaper of each axis (default: the scenario's, :func:`drive_shapers`).
    axes
        The drives to check.

    Raises
    ------
    ScenarioError
        Naming the key at fault, the move's end and ``simulation.t_end``.
    """
    t_end = scenario.simulation.t_end
    for axis in axes:
        d = getattr(scenario.drive, axis)
        if d.mode != "velocity" or d.distance == 0.0:
            continue
        shaper = (drive_shapers(scenario) if shapers is None else shapers)[axis]
        t_a, t_c, _ = move_phases(d.distance, d.v_max, d.a_max)
        ramps = jerk_time(d.a_max, d.j_max)
        end = d.start_time + move_duration(d, shaper)
        if end < t_end:
            continue
        key = f"drive.{axis}"
        late = f"the drive.{axis} move ends at {end:.6g} s, after simulation.t_end = {t_end:g} s"
        if d.start_time >= t_end:
            raise ScenarioError(
                f"{key}.start_time",
                f"the drive.{axis} move starts at {d.start_time:g} s, when the simulation (simulation.t_end = "
                f"{t_end:g} s) is over: nothing moves; start it earlier or lengthen simulation.t_end",
            )
        parts = {"start_time": d.start_time, "j_max": ramps, "shaper": shaper.duration, "move": 2.0 * t_a + t_c}
        culprit = max(parts, key=lambda k: parts[k])
        if culprit == "j_max":
            raise ScenarioError(
                f"{key}.j_max",
                f"the jerk limit {d.j_max:g} m/s^3 makes the acceleration ramps a_max / j_max = {ramps:.6g} s long: "
                f"{late}; raise drive.{axis}.j_max (0: no limit) or lengthen simulation.t_end",
            )
        if culprit == "start_time":
            raise ScenarioError(
                f"{key}.start_time",
                f"the move starts at {d.start_time:g} s: {late}; start it earlier or lengthen simulation.t_end",
            )
        if culprit == "shaper":
            raise ScenarioError(
                f"{key}.shaper",
                f"the {shaper.name} shaper lengthens the move by {shaper.duration:.6g} s: {late}; "
                "lengthen simulation.t_end",
            )
        raise ScenarioError(
            "simulation.t_end",
            f"{late} ({abs(d.distance):g} m at up to {d.v_max:g} m/s from t = {d.start_time:g} s): the run would stop "
            f"during the move; lengthen simulation.t_end beyond {end:.6g} s or shorten the move",
        )


def _drive_breaks(d: Drive, shaper: Shaper = UNSHAPED) -> list[float]:
    """Times where the drive's command changes slope (the step size is clamped there)."""
    if d.mode == "velocity" and d.distance != 0.0:
        return [
            d.start_time + c
            for c in move_corners(d.distance, d.v_max, d.a_max, shaper.times, jerk_time(d.a_max, d.j_max))
        ]
    if d.mode == "force":
        if d.force_table:
            return [row[0] for row in d.force_table]
        return [d.force_start, d.force_end]
    return []


def move_end_time(scenario: Scenario, shapers: dict[str, Shaper] | None = None) -> float:
    """Time [s] after which no drive changes its command any more (end of the last move;
    ``shapers`` default: the scenario's, :func:`drive_shapers`)."""
    return _move_end_time(scenario, drive_shapers(scenario) if shapers is None else shapers)


def _drive_row(d: Drive, start: float, feed_mass: float, resistance: float, shaper: Shaper = UNSHAPED) -> np.ndarray:
    row = np.zeros(_N_DRIVE)
    row[0] = {"free": 0.0, "force": 1.0, "velocity": 2.0}[d.mode]
    row[1], row[2], row[3] = d.force, d.force_start, d.force_end
    row[4] = len(d.force_table)
    row[5], row[6], row[7], row[8], row[9] = start, d.distance, d.v_max, d.a_max, d.start_time
    row[10], row[11] = loop_gains(feed_mass, d.bandwidth)
    row[12] = feed_mass
    row[13] = d.force_limit
    row[14] = resistance
    row[15] = jerk_time(d.a_max, d.j_max)
    row[16 : 16 + MAX_IMPULSES], row[16 + MAX_IMPULSES :] = shaper.arrays()
    return row


def _initial_state(model: str, scenario: Scenario, values: dict[str, float]) -> np.ndarray:
    ini = scenario.initial
    l_static = scenario.machine.hopper.length
    q = {
        "x": ini.x,
        "y": ini.y,
        "l": l_static + ini.l_offset,
        "theta_x": ini.theta_x,
        "theta_y": ini.theta_y,
        "z": 0.0,
        "theta_M": 0.0,
    }
    if model == "flex7" and ini.settle:
        k = 3.0 * values["EI"] * values["r"] / (ini.x**2 * (values["r"] - ini.x) ** 2)
        q["z"] = -(values["M"] + values["m"]) * values["g"] / (2.0 * k)
    rates = {"x": ini.x_dot, "y": ini.y_dot, "theta_x": ini.theta_x_dot, "theta_y": ini.theta_y_dot}
    names = [c.name for c in build_model(model).coordinates]
    return np.array([q[n] for n in names] + [rates.get(n, 0.0) for n in names], dtype=float)


def numeric_inputs(model: str, scenario: Scenario, shapers: dict[str, Shaper] | None = None) -> NumericInputs:
    """Arrays for the compiled kernel of ``model`` from a validated scenario, the drives
    shaped by ``shapers`` (default: the scenario's, :func:`drive_shapers`)."""
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; accepted: {', '.join(MODELS)}")
    values = parameter_values(model, scenario)  # also validates the model name
    params = np.array(list(values.values()), dtype=float)
    mach = scenario.machine
    feed = feed_masses(scenario)
    shapers = drive_shapers(scenario) if shapers is None else shapers
    drive = np.stack(
        [
            _drive_row(scenario.drive.x, scenario.initial.x, feed["x"], mach.damping.x, shapers["x"]),
            _drive_row(scenario.drive.y, scenario.initial.y, feed["y"], mach.damping.y, shapers["y"]),
        ]
    )
    n_tab = max(1, len(scenario.drive.x.force_table), len(scenario.drive.y.force_table))
    tables = np.zeros((2, 2, n_tab))
    for axis, d in enumerate((scenario.drive.x, scenario.drive.y)):
        if d.force_table:
            arr = np.asarray(d.force_table, dtype=float)
            tables[axis, 0, : len(arr)] = arr[:, 0]
            tables[axis, 1, : len(arr)] = arr[:, 1]
    loads = np.asarray(scenario.excitation.hopper_force_table, dtype=float).reshape(-1, 4)
    x_min, x_max = scenario.travel_range
    limits = np.array([x_min, x_max, 0.0, mach.frame.rail_length])
    sim = scenario.simulation
    breaks = sorted(
        {
            t
            for axis in ("x", "y")
            for t in _drive_breaks(getattr(scenario.drive, axis), shapers[axis])
            if 0.0 < t < sim.t_end
        }
    )
    n_out = int(math.floor(sim.t_end / sim.output_dt + 1e-9)) + 1
    t_out = np.arange(n_out) * sim.output_dt
    if t_out[-1] < sim.t_end - 1e-12:
        t_out = np.append(t_out, sim.t_end)
    return NumericInputs(
        model=model,
        state0=_initial_state(model, scenario, values),
        params=params,
        drive=drive,
        tables=tables,
        loads=loads,
        limits=limits,
        breaks=np.asarray(breaks, dtype=float),
        t_out=t_out,
        move_end=move_end_time(scenario, shapers),
        rtol=sim.rtol,
        atol=sim.atol,
        max_steps=sim.max_steps,
    )


@dataclass
class SimulationResults:
    """Time series and key scalars of one simulation (a :class:`~spreadsim.records.Result`).

    Attributes
    ----------
    dataset : xarray.Dataset over time ``t`` [s] with every state, rate, drive force,
        energy and hopper position, each with a ``units`` attribute.
    summary : key scalars (peak sway, residual sway, peak z, energy drift, solver
        statistics, provenance), the run's energy account (``energy_balance``) and its
        checks (``checks``: energy balance and bounded response, :mod:`spreadsim.lagrange.checks`);
        written as ``summary.json`` (:class:`~spreadsim.summaries.SimulationSummary`; given
        as its JSON dict, it is read into one).
    """

    model: str
    dataset: xr.Dataset
    summary: SimulationSummary = field(default_factory=lambda: SimulationSummary.from_json({}))

    def __post_init__(self) -> None:
        if not isinstance(self.summary, SimulationSummary):
            self.summary = SimulationSummary.from_json(self.summary)

    @property
    def status(self) -> str:
        return str(self.summary.solver["status"])

    @property
    def checks(self) -> tuple[Check, ...]:
        """The run's checks (those of its summary)."""
        return self.summary.checks or ()

    def to_xarray(self) -> xr.Dataset:
        return self.dataset

    def write(self, folder: str | Path) -> None:
        """Write ``timeseries.nc``, ``timeseries.csv`` (columns ``name_unit``) and ``summary.json`` into ``folder``."""
        folder = Path(folder)
        ds = self.dataset
        write_netcdf(ds, folder / "timeseries.nc", command=f"simulate {self.model}")
        names = ["t", *ds.data_vars]
        write_csv(folder / "timeseries.csv", {csv_column(str(n), ds[n].attrs["units"]): ds[n].values for n in names})
        write_summary(folder, self.summary.to_json())


def simulation_metrics(
    hopper_length: float,
    t_end: float,
    move_end: float,
    peak_theta_x: float,
    peak_theta_y: float,
    residual_theta_x: float,
    residual_theta_y: float,
    peak_z: float | None = None,
) -> dict[str, float | None]:
    """The sway metrics of a run's summary, from the extremes of its time series.

    The one definition behind :func:`simulate`'s ``summary.json`` and the study's
    vectorized batches (:func:`simulate_batch`, whose kernel finds the extremes).

    Parameters
    ----------
    hopper_length
        Static hanger length ``l`` [m]: sways in metres are ``l sin(theta)``.
    t_end, move_end
        Last time of the run and end of the last move [s]; the residual sway exists only
        when the run goes on after the move (``move_end < t_end``).
    peak_theta_x, peak_theta_y
        Largest ``|theta_x|``, ``|theta_y|`` of the run [rad].
    residual_theta_x, residual_theta_y
        Largest ``|theta_x|``, ``|theta_y|`` from ``move_end`` on [rad]; not read without
        a residual phase.
    peak_z
        Largest ``|z|`` (beam deflection, flex7) [m]; None: the model has none.

    Returns
    -------
    dict
        ``peak_theta_x_rad``, ``peak_theta_y_rad``, ``peak_sway_x_m``,
        ``residual_theta_x_rad``, ``residual_theta_y_rad``,
        ``residual_sway_amplitude_rad`` (the larger residual), ``residual_sway_amplitude_m``
        (the residual ones None without a residual phase) and, with ``peak_z``, ``peak_z_m``.
    """
    metrics: dict[str, float | None] = {
        "peak_theta_x_rad": float(peak_theta_x),
        "peak_theta_y_rad": float(peak_theta_y),
        "peak_sway_x_m": hopper_length * math.sin(peak_theta_x),
    }
    residual_keys = (
        "residual_theta_x_rad",
        "residual_theta_y_rad",
        "residual_sway_amplitude_rad",
        "residual_sway_amplitude_m",
    )
    if move_end < t_end:
        amplitude = max(float(residual_theta_x), float(residual_theta_y))
        residual = (float(residual_theta_x), float(residual_theta_y), amplitude, hopper_length * math.sin(amplitude))
        metrics.update(zip(residual_keys, residual))
    else:
        metrics.update(dict.fromkeys(residual_keys))
    if peak_z is not None:
        metrics["peak_z_m"] = float(peak_z)
    return metrics


def _summary(
    model: str, scenario: Scenario, inputs: NumericInputs, ds: xr.Dataset, stats: np.ndarray, wall: float
) -> SimulationSummary:
    t = ds["t"].values
    after = t >= inputs.move_end
    tx, ty = np.abs(ds["theta_x"].values), np.abs(ds["theta_y"].values)
    l_static = scenario.machine.hopper.length
    energy = ds["kinetic_energy"].values + ds["potential_energy"].values
    mach = scenario.machine
    # the energy is conserved only without dissipation and without work from outside: free
    # drives and no hopper force history (a driven run, e.g. the random-response check of the
    # vibration stage, gains or loses the work of its force)
    conservative = (
        mach.damping.x == 0 and mach.damping.y == 0 and mach.damping.l == 0
        and (model != "flex7" or mach.beams.damping_ratio == 0)
        and scenario.drive.x.mode == "free" and scenario.drive.y.mode == "free"
        and (inputs.loads.shape[0] == 0 or not np.any(inputs.loads[:, 1:]))
    )  # fmt: skip
    kinetic_scale = max(float(ds["kinetic_energy"].values.max()), 1e-300)
    summary: dict[str, Any] = {
        "model": model,
        "t_end_s": float(t[-1]),
        "move_end_s": inputs.move_end,
        **simulation_metrics(
            l_static,
            float(t[-1]),
            inputs.move_end,
            float(tx.max()),
            float(ty.max()),
            float(tx[after].max()) if after.any() else 0.0,
            float(ty[after].max()) if after.any() else 0.0,
            float(np.abs(ds["z"].values).max()) if "z" in ds else None,
        ),
        "peak_f_x_N": float(np.abs(ds["f_x"].values).max()),
        "peak_f_y_N": float(np.abs(ds["f_y"].values).max()),
        "final_x_m": float(ds["x"].values[-1]),
        "final_y_m": float(ds["y"].values[-1]),
        "energy_change_J": float(energy[-1] - energy[0]),
        "energy_drift_rel": _energy_drift(energy, kinetic_scale) if conservative else None,
        "energy_drift_note": "max|E(t)-E(0)| / max T(t); only for undamped, undriven runs (free drives, no hopper force)",
        "solver": {
            "method": "Dormand-Prince 5(4), PI step control, dense output (numba)",
            "status": "success",
            "message": STATUS_TEXT[0],
            "rtol": inputs.rtol,
            "atol": inputs.atol,
            "n_accepted": int(stats[2]),
            "n_rejected": int(stats[3]),
            "n_rhs": int(stats[4]),
        },
        "timing_s": {"integration": wall},
        "provenance": provenance(scenario, model=model),
    }
    if "z" in ds:
        z = ds["z"].values
        summary["min_z_m"] = float(z.min())
        summary["peak_theta_M_rad"] = float(np.abs(ds["theta_M"].values).max())
    return SimulationSummary(**summary)


def simulate(model: str, scenario: Scenario, shapers: dict[str, Shaper] | None = None) -> SimulationResults:
    """Simulate ``model`` (``rigid5`` or ``flex7``) over the scenario's time span.

    ``shapers``: the input shaper of each drive axis, designed by the caller
    (:func:`spreadsim.machine.shaping.drive_shapers`: the one that can shape a slosh mode);
    default the scenario's sway shapers (:func:`~spreadsim.lagrange.shaping.drive_shapers`).

    Raises
    ------
    SimulationError
        With the time reached and the reason, when the integration fails (travel range
        left, non-finite state, step limit, step underflow). No partial result is returned.

    Examples
    --------
    >>> import spreadsim
    >>> run = spreadsim.simulate("rigid5", spreadsim.load_scenario(None))
    >>> round(run.summary.peak_theta_x_rad, 3), run.dataset["theta_x"].shape
    (0.14, (2001,))
    """
    inputs = numeric_inputs(model, scenario, shapers)
    kernel = compiled_model(model)
    n_state = inputs.state0.shape[0]
    # the dense output on a finer grid for the energy balance; the output samples are the same
    t_fine, output_index = energy_grid(inputs.t_out, np.concatenate([inputs.breaks, inputs.loads[:, 0]]))
    s_fine = np.zeros((t_fine.shape[0], n_state))
    stats = np.zeros(5)
    start = time.perf_counter()
    status = kernel.integrate(
        inputs.state0, 0.0, t_fine, inputs.params, inputs.drive, inputs.tables, inputs.loads,
        inputs.limits, inputs.breaks, inputs.rtol, inputs.atol, inputs.max_steps, s_fine, stats,
    )  # fmt: skip
    wall = time.perf_counter() - start
    s_out = np.ascontiguousarray(s_fine[output_index])
    if status != 0:
        where = ""
        if status == 2:
            x_min, x_max = scenario.travel_range
            where = f"; allowed x in [{x_min:g}, {x_max:g}] m, y in [0, {scenario.machine.frame.rail_length:g}] m"
        raise SimulationError(
            f"{model} integration stopped at t = {stats[1]:.6g} s of {inputs.t_out[-1]:g} s: "
            f"{STATUS_TEXT.get(int(status), 'unknown failure')}{where}",
            t_reached=float(stats[1]),
            status=STATUS_TEXT.get(int(status), "failed"),
        )
    names = list(kernel.STATE_NAMES)
    forces = kernel.input_series(inputs.t_out, s_out, inputs.drive, inputs.tables, inputs.loads)
    energies = kernel.energy_series(s_out, inputs.params)
    extras = kernel.extra_series(s_out, inputs.params)
    rates = kernel.rate_series(inputs.t_out, s_out, inputs.params, inputs.drive, inputs.tables, inputs.loads)
    accelerations = kernel.hopper_acceleration_series(s_out, rates, inputs.params)
    data: dict[str, tuple[str, np.ndarray]] = {n: ("t", s_out[:, i]) for i, n in enumerate(names)}
    for i, n in enumerate(kernel.INPUT_NAMES):
        data[n] = ("t", forces[:, i])
    data["kinetic_energy"] = ("t", energies[:, 0])
    data["potential_energy"] = ("t", energies[:, 1])
    for i, n in enumerate(kernel.EXTRA_OUTPUT_NAMES):
        data[n] = ("t", extras[:, i])
    for i, c in enumerate("xyz"):
        data[f"hopper_a{c}"] = ("t", accelerations[:, i])
    ds = xr.Dataset(data, coords={"t": inputs.t_out})
    ds["t"].attrs.update(units="s", long_name="time")
    for n in ds.data_vars:
        ds[n].attrs.update(
            units=_UNITS.get(str(n), ""), long_name=_long_name(str(n))
        )  # a new series without them: write_netcdf refuses it
    ds.attrs.update(model=model, scenario_name=scenario.name, title=f"spreadsim {model} simulation")
    summary = _summary(model, scenario, inputs, ds, stats, wall)
    balance = lagrange_energy_balance(model, scenario, inputs, t_fine, s_fine, output_index)
    summary.energy_balance = balance.summary()
    shapers = drive_shapers(scenario) if shapers is None else shapers
    moves = {
        axis: (d.start_time, d.start_time + move_duration(d, shapers[axis]))
        for axis, d in (("x", scenario.drive.x), ("y", scenario.drive.y))
        if d.mode == "velocity" and d.distance != 0.0
    }
    work_dt = float(np.max(np.diff(t_fine))) if t_fine.size > 1 else 0.0
    summary.energy_balance["work_grid_interval_s"] = work_dt
    summary.checks = tuple(run_checks(model, scenario, ds, balance, inputs.move_end, moves, work_dt))
    ds.attrs["scenario_hash"] = summary.provenance["scenario_hash"]
    ds.attrs["spreadsim_version"] = summary.provenance["spreadsim_version"]
    return SimulationResults(model=model, dataset=ds, summary=summary)


def simulate_batch(model: str, scenarios: list[Scenario], shapers: list[dict[str, Shaper]] | None = None) -> xr.Dataset:
    """Simulate many variants of one model in parallel (numba ``prange``), keeping metrics only.

    All variants must share the output grid, tolerances and force tables; they may
    differ in every machine parameter, initial condition and move. Returns a Dataset
    over ``variant`` with the status and the sway/deflection metrics of each variant.
    ``shapers``: each variant's input shapers (:func:`simulate`'s), default its own.

    Examples
    --------
    >>> import spreadsim
    >>> paper = spreadsim.load_scenario(None)
    >>> batch = spreadsim.simulate_batch("rigid5", [paper, spreadsim.with_values(paper, {"machine.hopper.mass": 6000.0})])
    >>> batch.sizes["variant"], [int(v) for v in batch["status"].values]  # 0: ok (STATUS_TEXT)
    (2, [0, 0])
    """
    if not scenarios:
        raise ValueError("simulate_batch needs at least one scenario")
    designed = [None] * len(scenarios) if shapers is None else shapers  # each variant's, by default its own
    all_inputs = [numeric_inputs(model, s, d) for s, d in zip(scenarios, designed, strict=True)]
    first = all_inputs[0]
    for other in all_inputs[1:]:
        if other.t_out.shape != first.t_out.shape or not np.array_equal(other.t_out, first.t_out):
            raise ValueError("simulate_batch: all variants need the same simulation.t_end and output_dt")
        same_tables = np.array_equal(other.tables, first.tables) and np.array_equal(other.loads, first.loads)
        if (other.rtol, other.atol) != (first.rtol, first.atol) or not same_tables:
            raise ValueError("simulate_batch: all variants need the same tolerances, force tables and hopper loads")
    kernel = compiled_model(model)
    n_breaks = max(1, max(len(i.breaks) for i in all_inputs))
    breaks = np.full((len(all_inputs), n_breaks), np.inf)
    for b, inp in enumerate(all_inputs):
        breaks[b, : len(inp.breaks)] = inp.breaks
    s0 = np.stack([i.state0 for i in all_inputs])
    params = np.stack([i.params for i in all_inputs])
    drive = np.stack([i.drive for i in all_inputs])
    limits = np.stack([i.limits for i in all_inputs])
    move_end = np.array([i.move_end for i in all_inputs])
    final_state = np.zeros_like(s0)
    metrics = np.zeros((len(all_inputs), len(kernel.BATCH_METRICS)))
    kernel.integrate_batch(
        s0, first.t_out, params, drive, first.tables, first.loads, limits, breaks, move_end,
        first.rtol, first.atol, max(i.max_steps for i in all_inputs), final_state, metrics,
    )  # fmt: skip
    ds = xr.Dataset(
        {name: ("variant", metrics[:, k]) for k, name in enumerate(kernel.BATCH_METRICS)},
        coords={"variant": np.arange(len(all_inputs))},
    )
    ds["final_state"] = (("variant", "state"), final_state)
    ds = ds.assign_coords(state=list(kernel.STATE_NAMES))
    return ds


#: Largest energy drift max|E(t) - E(0)| / max T(t) of a conservative run that counts as a result.
ENERGY_DRIFT_LIMIT = 1e-3


def _energy_drift(energy: np.ndarray, kinetic_scale: float) -> float:
    """Relative energy drift of a conservative run; a drift beyond
    :data:`ENERGY_DRIFT_LIMIT` fails the run (the integration is wrong, not the physics)."""
    drift = float(np.abs(energy - energy[0]).max() / kinetic_scale)
    if not np.isfinite(drift) or drift > ENERGY_DRIFT_LIMIT:
        raise SimulationError(
            f"energy balance: an undamped, undriven run drifted by {drift:.3g} of its kinetic energy "
            f"(limit {ENERGY_DRIFT_LIMIT:g}); tighten simulation.rtol / simulation.atol",
            float("nan"),
            "energy drift",
        )
    return drift
