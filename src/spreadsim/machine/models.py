"""The models of a scenario run with the scenario's drive shapers (:mod:`spreadsim.machine.shaping`).

The analytic and multibody models take the input shaper of each drive as an input; these
are the runs of a scenario as it stands, the shapers designed here (``spreadsim.simulate``,
``spreadsim.simulate_batch`` and ``spreadsim.simulate_multibody`` are these functions).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .shaping import drive_shapers

if TYPE_CHECKING:
    import xarray as xr

    from spreadsim.lagrange.simulation import SimulationResults
    from spreadsim.multibody.flexbody import FlexibleBeam
    from spreadsim.multibody.results import MultibodyResults
    from spreadsim.scenario import Scenario

__all__ = ["simulate", "simulate_batch", "simulate_multibody"]


def simulate(model: str, scenario: Scenario) -> SimulationResults:
    """Simulate the analytic ``model`` (``rigid5`` or ``flex7``) over the scenario's time
    span, its drives shaped by the scenario's shapers
    (:func:`spreadsim.lagrange.simulation.simulate` with :func:`~spreadsim.machine.shaping.drive_shapers`).

    Parameters
    ----------
    model
        ``"rigid5"`` or ``"flex7"``.
    scenario
        Validated scenario.

    Returns
    -------
    SimulationResults
        The run's dataset and summary.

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
    from spreadsim.lagrange.simulation import simulate as run

    return run(model, scenario, drive_shapers(scenario))


def simulate_batch(model: str, scenarios: Sequence[Scenario]) -> xr.Dataset:
    """Simulate many variants of one analytic model in parallel, keeping metrics only, each
    variant's drives shaped by its own shapers (:func:`spreadsim.lagrange.simulation.simulate_batch`).

    Parameters
    ----------
    model
        ``"rigid5"`` or ``"flex7"``.
    scenarios
        The variants: the same output grid, tolerances and force tables; any machine
        parameters, initial conditions and moves.

    Returns
    -------
    xarray.Dataset
        Over ``variant``: the status and the sway/deflection metrics of each variant.

    Examples
    --------
    >>> import spreadsim
    >>> paper = spreadsim.load_scenario(None)
    >>> batch = spreadsim.simulate_batch("rigid5", [paper, spreadsim.with_values(paper, {"machine.hopper.mass": 6000.0})])
    >>> batch.sizes["variant"], [int(v) for v in batch["status"].values]  # 0: ok (STATUS_TEXT)
    (2, [0, 0])
    """
    from spreadsim.lagrange.simulation import simulate_batch as run

    return run(model, list(scenarios), [drive_shapers(s) for s in scenarios])


def simulate_multibody(scenario: Scenario, flex: list[FlexibleBeam] | None = None, **options: Any) -> MultibodyResults:
    """Simulate the multibody model over ``simulation.t_end``, its drives shaped by the
    scenario's shapers (:func:`spreadsim.multibody.simulate.simulate_multibody` with
    :func:`~spreadsim.machine.shaping.drive_shapers`).

    Parameters
    ----------
    scenario
        Validated scenario.
    flex
        The two flexible beams (``multibody.beams = "flexible"``,
        :func:`spreadsim.machine.beams.beams_for`).
    options
        ``coupling``, ``hopper_force``, ``suspension_force`` and the keyword arguments of
        :func:`~spreadsim.multibody.model.build_model`, as
        :func:`spreadsim.multibody.simulate.simulate_multibody` takes them.

    Returns
    -------
    MultibodyResults
        The run's series and summary.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.with_values(spreadsim.load_scenario(None), {"multibody.beams": "rigid", "simulation.t_end": 2.0})
    >>> run = spreadsim.simulate_multibody(scenario)
    >>> round(run.summary.peak_theta_x_rad, 3), run.summary.n_ode2
    (0.078, 20)
    """
    from spreadsim.multibody.simulate import simulate_multibody as run

    return run(scenario, flex, shapers=drive_shapers(scenario), **options)
