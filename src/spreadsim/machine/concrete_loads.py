"""The concrete's loads on the multibody model's hopper: which one-way load history a run
applies (:func:`concrete_loads`) and which equivalent slosh model carries the concrete
(:func:`equivalent_slosh`), decided once for every stage and command.

The one-way route's loads, in this order: the CFD wall loads of the slosh stage when its
run followed the machine's move (:func:`cfd_loads_refusal` says why not otherwise), the
table ``excitation.hopper_force_table``, else the equivalent slosh model driven by the
hopper motion of an uncoupled run (:data:`ONEWAY_PAPER`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.errors import SpreadsimError
from spreadsim.scenario import Scenario

__all__ = [
    "ConcreteLoads",
    "concrete_loads",
    "cfd_loads_refusal",
    "cfd_load_table",
    "check_load_table",
    "equivalent_slosh",
    "source_text",
    "ONEWAY_PAPER",
    "ONEWAY_REPLAY",
]

#: what the one-way route's loads are when no CFD loads or table are given
ONEWAY_PAPER = (
    "equivalent spring-mass slosh model driven by the hopper motion of the run with rigid concrete (the paper's "
    "assumption: the concrete does not change the hopper's motion), in the frame of the hopper on its hanger, "
    "its loads applied without feedback"
)
#: ... and replayed on the two-way run's own motion (a check of the load transfer)
ONEWAY_REPLAY = (
    "the same slosh model's loads computed on the two-way run's own hopper motion and applied without feedback: "
    "must give the two-way sway back"
)


@dataclass(frozen=True)
class ConcreteLoads:
    """A one-way load history of the concrete on the hopper, beyond its rigid motion.

    Attributes
    ----------
    table
        Rows ``[t, F_x, F_y, F_z]`` [s, N] (the format of ``excitation.hopper_force_table``),
        or None when made from an uncoupled run (``source`` ``"equivalent"``).
    source
        ``"cfd"``, ``"table"`` or ``"equivalent"``.
    description
        One line for the summary and the report.
    """

    table: list[list[float]] | None
    source: str
    description: str


def _cfd_follows_move(scenario: Scenario, slosh: dict[str, Any]) -> str:
    """``""`` when the slosh run's hopper followed the machine's move, else why not."""
    if slosh.get("loading") != "acceleration":
        return (
            f"the CFD run was loaded by {slosh.get('loading', 'an unknown loading')} (slosh.loading), "
            "not by the machine's move"
        )
    return (
        "the CFD run followed the move in a level hopper (slosh.loading = 'acceleration'), but the hopper tilts with "
        "its hanger: its loads belong to another frame"
    )


def cfd_loads_refusal(scenario: Scenario, has_loads: bool, slosh_summary: dict[str, Any] | None) -> str:
    """``""`` when the CFD wall loads (``has_loads``: the slosh stage's are there) are the
    one-way loads, else why not. They are unless the slosh stage's summary
    ``slosh_summary`` shows that its run did not follow the machine's move; loads given
    without a summary (``--loads``) are taken as the user's word."""
    if not has_loads:
        return "no CFD loads (the slosh stage did not run)"
    return "" if slosh_summary is None else _cfd_follows_move(scenario, slosh_summary)


def cfd_load_table(scenario: Scenario, loads_csv: Path) -> list[list[float]]:
    """The CFD wall loads as a one-way table: ``loads.csv`` minus the loads of the
    concrete moving rigidly with the hopper (weight and ``-m a`` of the applied hopper
    acceleration), which the multibody hopper mass already carries."""
    from spreadsim.slosh.loading import trapezoid_acceleration
    from spreadsim.slosh.loads import read_loads

    table = read_loads(loads_csv)
    fd, _ = table.dynamic()
    if scenario.slosh.acceleration_table:
        acc = np.asarray(scenario.slosh.acceleration_table, dtype=float)
    else:
        from .shaping import drive_shaper

        d = scenario.drive.x
        acc = trapezoid_acceleration(
            d.distance, d.v_max, d.a_max, d.start_time, float(table.t[-1]), drive_shaper(scenario, "x"), d.j_max
        )
    mass = -table.static[1] / scenario.environment.gravity  # F_z at rest = -m g
    ax = np.interp(table.t, acc[:, 0], acc[:, 1], left=0.0, right=0.0)
    az = np.interp(table.t, acc[:, 0], acc[:, 2], left=0.0, right=0.0)
    fx = fd[:, 0] + mass * ax
    fz = fd[:, 1] + mass * az
    rows = [[float(t), float(x), 0.0, float(z)] for t, x, z in zip(table.t, fx, fz)]
    if rows and rows[0][0] > 0.0:
        rows.insert(0, [0.0, 0.0, 0.0, 0.0])
    return rows


def concrete_loads(
    scenario: Scenario,
    cfd_loads: Path | None,
    refusal: str,
    slosh_summary: dict[str, Any] | None = None,
    origin: str = "",
) -> ConcreteLoads:
    """The one-way concrete loads of the paper's route for this scenario (see the module).

    ``cfd_loads``: the slosh stage's ``loads.csv`` when :func:`cfd_loads_refusal` gave no
    ``refusal`` (else None, and the refusal is said in the description); ``slosh_summary``
    and ``origin`` (where the loads came from) describe them.
    """
    if cfd_loads is not None and not refusal:
        what = (
            f"{slosh_summary.get('mesh_cells', '?')} cells, {slosh_summary.get('t_end_s', '?')} s"
            if slosh_summary
            else origin
        )
        return ConcreteLoads(
            cfd_load_table(scenario, cfd_loads),
            "cfd",
            f"CFD wall loads ({cfd_loads.name}, {what}), the concrete's rigid motion removed; zero after the CFD record",
        )
    if scenario.excitation.hopper_force_table:
        return ConcreteLoads(
            [list(map(float, r)) for r in scenario.excitation.hopper_force_table],
            "table",
            "excitation.hopper_force_table",
        )
    return ConcreteLoads(None, "equivalent", f"{ONEWAY_PAPER} (CFD loads not used: {refusal})")


def check_load_table(table: list[list[float]]) -> None:
    """Refuse a concrete load table that is not finite rows ``[t, F_x, F_y, F_z]`` with
    strictly increasing times (:class:`~spreadsim.errors.SpreadsimError`)."""
    arr = np.asarray(table, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4 or not np.all(np.isfinite(arr)):
        raise SpreadsimError("multibody: the concrete load table is not finite rows [t, F_x, F_y, F_z]")
    if np.any(np.diff(arr[:, 0]) <= 0.0):
        raise SpreadsimError("multibody: the concrete load table's times do not increase strictly")


def equivalent_slosh(
    scenario: Scenario, calibration: Path | None, explicit: bool = False
) -> tuple[Any, dict[str, Any]]:
    """The equivalent slosh model (None: the concrete moves with the hopper) and where it
    came from, by the one rule of :func:`spreadsim.slosh.selection.select_slosh_model`:
    the slosh stage's calibration (``calibration``) when it is of this hopper and
    concrete, else potential theory with a damping valid for this concrete; a file given
    on the command line (``explicit``, ``--slosh-model``) that does not fit is an error."""
    from spreadsim.slosh.selection import select_slosh_model

    return select_slosh_model(scenario, calibration, explicit=explicit, axes="xy")


def source_text(source: dict[str, Any]) -> str:
    """A slosh model's source and its reason in one line."""
    return source["source"] + (f" ({source['reason']})" if source.get("reason") else "")
