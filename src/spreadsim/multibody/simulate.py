"""Time integration of the multibody model: ``simulate_multibody(scenario) -> MultibodyResults``.

One call of :func:`simulate_multibody` runs the model alone (``coupling="none"``) or with
the concrete loads of ``excitation.hopper_force_table`` (``coupling="oneway"``,
:func:`table_force`): it builds a :class:`~spreadsim.multibody.subsystem.MultibodySubsystem`
(whose ``init / step / outputs`` a co-simulation master, :mod:`spreadsim.cosim`, can
drive itself), runs it over ``simulation.t_end`` and summarizes the run
(:mod:`spreadsim.multibody.results`). The drive law is :mod:`spreadsim.multibody.drive`'s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from spreadsim.motion.shapers import Shaper
from spreadsim.scenario import Scenario

from .flexbody import FlexibleBeam
from .results import MultibodyResults, summarize
from .subsystem import MultibodySubsystem

__all__ = ["simulate_multibody", "table_force"]


def table_force(table: list[list[float]]) -> Callable[[float], np.ndarray]:
    """``f(t) -> (F_x, F_y, F_z)`` interpolating ``[[t, F_x, F_y, F_z], ...]`` (zero outside).

    Parameters
    ----------
    table
        Rows ``[t, F_x, F_y, F_z]`` [s, N] in time order (the one-way concrete loads).

    Returns
    -------
    callable
        The hopper force [N] at ``t``, linear between the rows and zero outside the table.
    """
    arr = np.asarray(table, dtype=float).reshape(-1, 4)

    def force(t: float) -> np.ndarray:
        if len(arr) == 0 or t < arr[0, 0] or t > arr[-1, 0]:
            return np.zeros(3)
        return np.array([np.interp(t, arr[:, 0], arr[:, k]) for k in (1, 2, 3)])

    return force


def simulate_multibody(
    scenario: Scenario,
    flex: list[FlexibleBeam] | None = None,
    *,
    coupling: str = "none",
    hopper_force: Callable[[float], np.ndarray] | None = None,
    suspension_force: Callable[[float], np.ndarray] | None = None,
    shapers: Mapping[str, Shaper] | None = None,
    **build: Any,
) -> MultibodyResults:
    """Simulate the multibody model over ``simulation.t_end``.

    Parameters
    ----------
    scenario
        Validated scenario.
    flex
        The two flexible beams (``multibody.beams = "flexible"``).
    coupling
        ``"none"`` (no concrete loads) or ``"oneway"`` (``hopper_force``, by default the
        table ``excitation.hopper_force_table``). Two-way coupling runs through
        :func:`spreadsim.cosim.master.cosimulate`.
    hopper_force
        ``f(t) -> (F_x, F_y, F_z)`` for one-way coupling.
    suspension_force
        With ``"oneway"``: a force [N] on the trolley's suspension point at ``t`` (the hanger's
        end of a load couple on the hopper, :func:`spreadsim.machine.routes.rom_force_table`), or None.
    shapers
        The input shaper of each drive axis (:func:`spreadsim.machine.shaping.drive_shapers`);
        None for a scenario whose moves are not shaped.
    build
        Keyword arguments of :func:`~spreadsim.multibody.model.build_model`.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.with_values(spreadsim.load_scenario(None), {"multibody.beams": "rigid", "simulation.t_end": 2.0})
    >>> run = spreadsim.simulate_multibody(scenario)
    >>> round(run.summary.peak_theta_x_rad, 3), run.summary.n_ode2
    (0.078, 20)
    """
    if coupling not in ("none", "oneway"):
        raise ValueError(
            f"coupling must be 'none' or 'oneway' here (got {coupling!r}); two-way runs through spreadsim.cosim"
        )
    if coupling == "oneway" and hopper_force is None:
        hopper_force = table_force(scenario.excitation.hopper_force_table)
    sub = MultibodySubsystem(
        scenario,
        flex,
        hopper_force if coupling == "oneway" else None,
        suspension_force if coupling == "oneway" else None,
        shapers=shapers,
        **build,
    )
    sub.init()
    sub.step(scenario.simulation.t_end)
    ds = sub.collect()
    ds.attrs.update(
        model="multibody", scenario_name=scenario.name, coupling=coupling, title="spreadsim multibody simulation"
    )
    return MultibodyResults(ds, summarize(sub, ds, coupling))
