"""The work a command or stage will do, estimated from the scenario before it starts, and
the limits beyond which it is refused unless ``--allow-large``.

Every long-running command (``simulate``, ``multibody``, ``slosh``, ``vibration``,
``beam``, ``plan``, ``run``, ``study``) estimates its work with the functions here and
hands the estimates to :func:`refuse_large` before it writes anything: a typo such as
``multibody.time_step = 1e-9`` or ``slosh.write_interval = 1e-7`` would otherwise start
hours of computing or fill the disk. Each :class:`Work` is one product of sizes (time
steps × state size, output samples × fields, CFD cells × time steps, snapshots × cells)
with its limit; the limits are about an hour of one core of the 2-core machine the
project is measured on (docs/benchmarks.md), or a size the disk and memory of such a
machine hold comfortably, each with its reason (:data:`LIMITS`, docs/run.md).

The estimates are made from the scenario alone, in microseconds: no mesh is built, no
model linearized, no shaper designed. They are lower bounds where the solver adapts its
time step (the ODE integrator's steps, the CFD's Courant-limited steps).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from spreadsim.scenario import Scenario, ScenarioError

__all__ = [
    "Limit",
    "LIMITS",
    "Work",
    "Estimate",
    "WorkTooLarge",
    "refuse_large",
    "simulation_work",
    "multibody_work",
    "slosh_work",
    "beam_work",
    "vibration_work",
    "plan_work",
    "stage_work",
    "ODE_STEPS_PER_S",
    "SNAPSHOT_BYTES_PER_CELL",
]


@dataclass(frozen=True)
class Limit:
    """The largest accepted amount of one kind of work, in ``unit``, and why."""

    amount: float
    unit: str
    reason: str


#: The limits of every kind of work (without ``--allow-large``), with their reasons.
LIMITS: dict[str, Limit] = {
    "ode": Limit(
        1.0e10,
        "state-steps",
        "about an hour of one core: the compiled Dormand-Prince kernel takes about 0.35 us per step and state "
        "(rigid5: 19 614 steps of 10 states in 0.067 s)",
    ),
    "output": Limit(
        5.0e7,
        "values",
        "400 MB of float64 series in memory, written again as NetCDF and about 1 GB of CSV "
        "(the paper's 20 s at 10 ms: 6e4 values)",
    ),
    "multibody": Limit(
        2.0e8,
        "coordinate-steps",
        "about an hour of one core: the exudyn model takes about 18 us per step and coordinate "
        "(2000 steps of 124 coordinates in 4.4 s)",
    ),
    "cfd": Limit(
        2.0e9,
        "cell-steps",
        "about 2 hours on one core: interFoam takes about 3 us per cell and time step",
    ),
    "snapshots": Limit(
        2.0e9,
        "bytes",
        "2 GB of field snapshots in the result's case folder, 17 times the paper case's 118 MB "
        "(81 snapshots of 9600 cells); reading them back for the figures takes minutes per GB",
    ),
    "fe": Limit(
        5.0e5,
        "DOFs",
        "9 times the paper's full beam mesh (55 692 DOFs in about 50 s); assembly and the sparse eigensolution "
        "grow faster than the DOFs, to about an hour",
    ),
    "random": Limit(
        2.0e6,
        "samples",
        "the random-response check integrates the nonlinear model through every sample of its input "
        "(the paper's 300 s at 5 ms: 6e4 samples)",
    ),
}

#: Accepted steps per simulated second of the analytic models at ``rtol = 1e-8`` (the
#: paper scenario: rigid5 2600 and flex7 4332 steps over 20 s); the count grows as
#: ``rtol^(-1/5)`` (Dormand-Prince 5(4)), more where round-off limits the step.
ODE_STEPS_PER_S: dict[str, float] = {"rigid5": 130.0, "flex7": 220.0}
#: States (coordinates and rates) and series in ``timeseries.nc`` of the analytic models.
ODE_STATES: dict[str, int] = {"rigid5": 10, "flex7": 14}
ODE_FIELDS: dict[str, int] = {"rigid5": 23, "flex7": 30}
#: Loosest rtol of a fast simulation (``spreadsim.stages.simulate.FAST_RTOL``).
FAST_RTOL = 1e-6

#: Multibody coordinates besides the beams' (trolley, hopper, cart, wheels, drive lines:
#: 32 in the paper's model), the series of ``timeseries.nc``, and the output interval of a
#: fast run (``spreadsim.stages.multibody.FAST_OUTPUT_DT``).
MULTIBODY_RIGID_COORDINATES = 32
MULTIBODY_FIELDS = 44
MULTIBODY_FAST_OUTPUT_DT = 0.02

#: Bytes of one cell in one field snapshot of the CFD case (the ASCII fields alpha, U,
#: p, p_rgh and the face fluxes; measured: 606 MB for 3697 snapshots of 1080 cells).
SNAPSHOT_BYTES_PER_CELL = 152.0


@dataclass(frozen=True)
class Work:
    """One estimated product of sizes of a command's work.

    Attributes
    ----------
    what
        What is estimated, e.g. ``"multibody time integration"``.
    kind
        The key of its limit in :data:`LIMITS`.
    amount
        The estimate, in the limit's unit.
    detail
        How it is made, e.g. ``"1e+10 steps of 1e-09 s over 10 s x about 124 coordinates"``.
    key
        The scenario key the refusal names (the one to change).
    hint
        What to change, e.g. ``"raise multibody.time_step or shorten simulation.t_end"``.
    """

    what: str
    kind: str
    amount: float
    detail: str
    key: str
    hint: str

    @property
    def limit(self) -> Limit:
        """Its limit."""
        return LIMITS[self.kind]

    def times(self, factor: float, why: str) -> Work:
        """The same work done ``factor`` times (``why``: e.g. ``"5 profiles"``)."""
        return Work(self.what, self.kind, self.amount * factor, f"{why} x ({self.detail})", self.key, self.hint)

    def message(self) -> str:
        """The one line of a refusal: the estimate, the limit and its reason, what to change."""
        lim = self.limit
        return (
            f"{self.what} estimated at {self.amount:.3g} {lim.unit} ({self.detail}), beyond the limit of "
            f"{lim.amount:.3g} {lim.unit} ({lim.reason}); {self.hint}, or add --allow-large"
        )


@dataclass
class Estimate:
    """The estimates of one command or stage and the warnings found on the way."""

    works: list[Work] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def __add__(self, other: Estimate) -> Estimate:
        return Estimate(self.works + other.works, self.warnings + [w for w in other.warnings if w not in self.warnings])

    def times(self, factor: float, why: str) -> Estimate:
        """The same work done ``factor`` times."""
        return Estimate([w.times(factor, why) for w in self.works], list(self.warnings))


class WorkTooLarge(ScenarioError):
    """Work estimated beyond its limit (a bad input: exit code 2, one line naming the key)."""


def refuse_large(estimates: Estimate | Iterable[Work], allow_large: bool = False) -> list[str]:
    """Refuse work beyond its limit; the warnings of the estimate, each once.

    Parameters
    ----------
    estimates
        An :class:`Estimate` or its works.
    allow_large
        Accept any amount (``--allow-large``).

    Returns
    -------
    list of str
        The warnings, without repetitions.

    Raises
    ------
    WorkTooLarge
        The first work beyond its limit (unless ``allow_large``): its key and :meth:`Work.message`.
    """
    est = estimates if isinstance(estimates, Estimate) else Estimate(list(estimates))
    if not allow_large:
        for work in est.works:
            if not work.amount <= work.limit.amount:  # NaN counts as beyond
                raise WorkTooLarge(work.key, work.message())
    return list(dict.fromkeys(est.warnings))


# --------------------------------------------------------------------------- the estimates
def _outputs(what: str, t_end: float, output_dt: float, fields: int) -> Work:
    n = math.floor(t_end / output_dt + 1e-9) + 1
    return Work(
        f"{what} output",
        "output",
        float(n * fields),
        f"{n:.3g} samples of {output_dt:g} s over {t_end:g} s x {fields} series",
        "simulation.output_dt",
        "raise simulation.output_dt or shorten simulation.t_end",
    )


def simulation_work(scenario: Scenario, model: str, fast: bool = False, t_end: float | None = None) -> Estimate:
    """The analytic simulation of ``model`` (``rigid5`` or ``flex7``): accepted time steps
    (at least, from :data:`ODE_STEPS_PER_S`; at most ``simulation.max_steps``) × states,
    and output samples × series. ``t_end``: another end time than ``simulation.t_end``
    (the plan runs each profile until 10 s after its move)."""
    sim = scenario.simulation
    t_end = sim.t_end if t_end is None else t_end
    rtol = max(sim.rtol, FAST_RTOL) if fast else sim.rtol
    steps = min(float(sim.max_steps), t_end * ODE_STEPS_PER_S[model] * (1e-8 / rtol) ** 0.2)
    states = ODE_STATES[model]
    return Estimate(
        [
            Work(
                f"{model} time integration",
                "ode",
                steps * states,
                f"at least {steps:.3g} steps over {t_end:g} s at rtol {rtol:g} x {states} states",
                "simulation.max_steps" if steps >= sim.max_steps else "simulation.t_end",
                "shorten simulation.t_end, loosen simulation.rtol or lower simulation.max_steps",
            ),
            _outputs(model, t_end, sim.output_dt, ODE_FIELDS[model]),
        ]
    )


def multibody_coordinates(scenario: Scenario) -> int:
    """About how many ODE2 coordinates the multibody model has: the rigid parts and, with
    flexible beams, per beam its kept modes (``multibody.beam_modes``; 0: the Craig-Bampton
    basis, ``cb_modes`` + the 12 end and 3 per station interface shapes) and at most one
    static correction shape per station and direction (124 for the paper's fast run)."""
    mb, b = scenario.multibody, scenario.machine.beams
    if mb.beams == "rigid":
        return MULTIBODY_RIGID_COORDINATES + 6
    modes = mb.beam_modes or (b.cb_modes + 12 + 3 * b.interface_stations)
    static = len(mb.beam_static_correction) * (b.interface_stations + 1) if mb.beam_modes else 0
    return MULTIBODY_RIGID_COORDINATES + 2 * (modes + static)


def multibody_work(
    scenario: Scenario, fast: bool = False, coupling: str = "none", runs: int = 1, modal_file: bool = False
) -> Estimate:
    """The multibody model: time steps × coordinates and output samples × series (``runs``
    runs of it), with the beam FE when flexible beams have no modal file (``modal_file``:
    one is given on the command line) and the CFD of a ``twoway-cfd`` co-simulation
    (restarted every macro step: its steps are the CFD's)."""
    sim, mb = scenario.simulation, scenario.multibody
    t_end = min(sim.t_end, 5.0) if fast and coupling == "twoway-cfd" else sim.t_end
    output_dt = max(sim.output_dt, MULTIBODY_FAST_OUTPUT_DT) if fast else sim.output_dt
    steps = t_end / mb.time_step
    n = multibody_coordinates(scenario)
    est = Estimate(
        [
            Work(
                "multibody time integration",
                "multibody",
                steps * n,
                f"{steps:.3g} steps of {mb.time_step:g} s over {t_end:g} s x about {n} coordinates",
                "multibody.time_step",
                "raise multibody.time_step or shorten simulation.t_end",
            ),
            _outputs("multibody", t_end, output_dt, MULTIBODY_FIELDS),
        ]
    )
    if runs > 1:
        est = est.times(runs, f"{runs} runs")
    if mb.beams == "flexible" and not (mb.modal_file or modal_file):
        est = est + beam_work(scenario, fast)
    if coupling == "twoway-cfd":
        est = est + slosh_work(scenario, fast, t_end=t_end)
    return est


def slosh_work(scenario: Scenario, fast: bool = False, t_end: float | None = None) -> Estimate:
    """The CFD of the slosh stage: cells × time steps (at least: the step is at most
    ``slosh.max_time_step`` and lands on every snapshot and sample time), and snapshots ×
    cells × :data:`SNAPSHOT_BYTES_PER_CELL` (the field snapshots of the case folder). Warns
    when ``slosh.n_procs`` asks for more MPI ranks than the machine has cores."""
    from spreadsim.machine.slosh_case import cell_counts

    sl, geo = scenario.slosh, scenario.machine.hopper.geometry
    three_d = sl.dimension == "3d"
    nx, nz, ny, run_end = cell_counts(sl, geo, fast, three_d)
    t_end = run_end if t_end is None else min(t_end, run_end)
    cells = nx * nz * (ny if three_d else 1)
    write = min(sl.write_interval, t_end)
    dt = min(sl.max_time_step, write, sl.sample_interval)
    steps = t_end / dt
    snapshots = math.floor(t_end / write + 1e-9) + 1
    shape = f"{nx} x {nz}" + (f" x {ny}" if three_d else "") + " cells"
    est = Estimate(
        [
            Work(
                "slosh CFD",
                "cfd",
                cells * steps,
                f"{shape} x at least {steps:.3g} time steps of at most {dt:g} s over {t_end:g} s",
                next(
                    k
                    for k, v in (
                        ("slosh.write_interval", write),
                        ("slosh.sample_interval", sl.sample_interval),
                        ("slosh.max_time_step", sl.max_time_step),
                    )
                    if v == dt
                ),
                "use fewer cells (slosh.cells_x, slosh.cells_z), a shorter slosh.t_end or longer "
                "slosh.write_interval and slosh.sample_interval",
            ),
            Work(
                "slosh field snapshots",
                "snapshots",
                snapshots * cells * SNAPSHOT_BYTES_PER_CELL,
                f"{snapshots:.3g} snapshots every {write:g} s x {cells} cells x {SNAPSHOT_BYTES_PER_CELL:g} bytes",
                "slosh.write_interval",
                "raise slosh.write_interval (0.05 s draws the paper's snapshots) or use fewer cells",
            ),
        ]
    )
    cores = os.cpu_count() or 1
    if sl.n_procs > cores:
        est.warnings.append(
            f"slosh.n_procs = {sl.n_procs} MPI ranks on a machine with {cores} cores: the ranks take turns on the "
            f"cores and wait for each other every time step, so the CFD runs slower than on {cores}; "
            "slosh.n_procs = 0 chooses from the mesh and the idle cores"
        )
    return est


def beam_work(scenario: Scenario, fast: bool = False) -> Estimate:
    """The beam FE chain: the DOFs of its HexS2 mesh (from the element counts, before meshing)."""
    from spreadsim.fem.beam import stage_mesh
    from spreadsim.fem.mesh import estimate_dofs, section_rectangles

    b = scenario.machine.beams
    req = stage_mesh(scenario, fast)
    dofs = estimate_dofs(section_rectangles(b.section), req)
    return Estimate(
        [
            Work(
                "beam FE",
                "fe",
                float(dofs),
                f"{dofs} DOFs of {req.elements_along} elements along, {req.flange_elements_width} across the flange, "
                f"{req.web_elements_height} over the web, {req.thickness_elements} through the plates",
                "machine.beams.mesh.elements_along",
                "use fewer elements (machine.beams.mesh.*)",
            )
        ]
    )


def vibration_work(scenario: Scenario, model: str, fast: bool = False, modal_file: bool = False) -> Estimate:
    """The vibration analysis of ``model``: the samples of the random-response check
    (rigid5, flex7) and, for the multibody model without a modal file (``modal_file``: one
    is given on the command line), the beam FE."""
    vib = scenario.vibration
    duration = min(vib.random_duration, 40.0) if fast else vib.random_duration  # stages.vibration.FAST_LIMITS
    est = Estimate()
    if model in ODE_STATES and duration > 0:
        samples = duration / vib.random_dt
        est.works.append(
            Work(
                f"{model} random-response check",
                "random",
                samples,
                f"{duration:g} s of random input at {vib.random_dt:g} s",
                "vibration.random_dt",
                "raise vibration.random_dt or shorten vibration.random_duration (0 skips the check)",
            )
        )
    mb = scenario.multibody
    if model == "multibody" and mb.beams == "flexible" and not (mb.modal_file or modal_file):
        est = est + beam_work(scenario, fast)
    return est


def _move_end(scenario: Scenario, axis: str) -> float:
    """End [s] of the unshaped move of ``drive.<axis>`` (shapers add at most a period of the sway)."""
    d = getattr(scenario.drive, axis)
    dist = abs(d.distance)
    if d.mode != "velocity" or dist == 0.0:
        return 0.0
    if d.v_max * d.v_max / d.a_max > dist:
        t_a, t_c = math.sqrt(dist / d.a_max), 0.0
    else:
        t_a, t_c = d.v_max / d.a_max, (dist - d.v_max * d.v_max / d.a_max) / d.v_max
    return d.start_time + 2.0 * t_a + t_c + (d.a_max / d.j_max if d.j_max > 0.0 else 0.0)


def plan_work(scenario: Scenario, axis: str, profiles: Sequence[str], checks: Sequence[str]) -> Estimate:
    """The motion plan: per profile, flex7 until 10 s after the move, the multibody model
    and the CFD, as ``checks`` asks."""
    n = len(profiles)
    why = f"{n} profile{'s' if n != 1 else ''}"
    t_end = max(scenario.simulation.t_end, _move_end(scenario, axis) + 10.0)
    est = Estimate()
    if "flex7" in checks:
        est = est + simulation_work(scenario, "flex7", t_end=t_end).times(n, why)
    if "multibody" in checks:
        est = est + multibody_work(scenario).times(n, why)
    if "slosh" in checks:
        est = est + slosh_work(scenario).times(n, why)
    return est


def stage_work(stage: str, scenario: Scenario, fast: bool = False) -> Estimate:
    """The work of the chain's stage ``stage`` (what :mod:`spreadsim.stages` runs for it);
    nothing for a stage without an estimate."""
    if stage in ("simulate_rigid5", "simulate_flex7"):
        return simulation_work(scenario, stage.removeprefix("simulate_"), fast)
    if stage == "slosh":
        return slosh_work(scenario, fast)
    if stage == "beam":
        return beam_work(scenario, fast)
    if stage == "multibody":  # the one-way run and the two-way run beside it
        return multibody_work(scenario, fast, runs=2)
    if stage == "vibration":
        return vibration_work(scenario, "rigid5", fast) + vibration_work(scenario, "flex7", fast)
    if stage == "plan":
        shaped = [a for a in ("x", "y") if getattr(scenario.drive, a).shaper != "none"]
        return plan_work(scenario, shaped[0], ["trapezoid", "zv", "zvd", "ei"], ["flex7"]) if shaped else Estimate()
    return Estimate()
