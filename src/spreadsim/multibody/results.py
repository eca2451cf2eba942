"""The results of a multibody run: its series and summary, and how they are written.

:class:`MultibodyResults` holds the ``dataset`` of
:meth:`~spreadsim.multibody.subsystem.MultibodySubsystem.collect` and the ``summary``
of :func:`summarize` (peak sway, wheel forces, motor torques, beam deflection,
:func:`beam_stress`, the energy account and the run's checks); :meth:`MultibodyResults.write`
writes ``timeseries.nc`` and ``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from spreadsim.records import Check
from spreadsim.results import provenance, write_netcdf, write_summary
from spreadsim.summaries import MultibodySummary
from spreadsim.verdicts import EnergyBalance

from .checks import run_checks
from .energy import multibody_energy_balance
from .flexbody import von_mises
from .model import SpreaderModel

if TYPE_CHECKING:  # only for the annotation: the subsystem does not need its results' module
    from .subsystem import MultibodySubsystem

__all__ = ["MultibodyResults", "MultibodySummary", "summarize", "beam_stress"]


@dataclass
class MultibodyResults:
    """Time series and key scalars of one multibody run (``dataset``, ``summary``; a
    :class:`~spreadsim.records.Result`). ``summary`` is a
    :class:`~spreadsim.summaries.MultibodySummary`; given as its JSON dict (:func:`summarize`'s),
    it is read into one."""

    dataset: xr.Dataset
    summary: MultibodySummary = field(default_factory=lambda: MultibodySummary.from_json({}))

    def __post_init__(self) -> None:
        if not isinstance(self.summary, MultibodySummary):
            self.summary = MultibodySummary.from_json(self.summary)

    @property
    def checks(self) -> tuple[Check, ...]:
        """The run's checks (those of its summary)."""
        return self.summary.checks or ()

    def to_xarray(self) -> xr.Dataset:
        """The run's series (the ``dataset`` itself, as the other models' results give theirs)."""
        return self.dataset

    def write(self, folder: str | Path) -> None:
        """Write ``timeseries.nc`` and ``summary.json`` into ``folder``."""
        folder = Path(folder)
        write_netcdf(
            self.dataset,
            folder / "timeseries.nc",
            command=f"multibody ({self.summary.coupling or 'none'} coupling)",
        )
        write_summary(folder, self.summary.to_json())


def beam_stress(model: SpreaderModel, ds: xr.Dataset) -> dict[str, Any]:
    """Max von Mises stress [Pa] on the flexible beams over the run, with where and when.

    Parameters
    ----------
    model
        The run's model (its flexible beams' stress recovery).
    ds
        The run's series with the beams' reduced coordinates ``beam0_q``, ``beam1_q``.

    Returns
    -------
    dict
        ``max_von_mises_Pa`` and, when above zero, the beam, element, location, time,
        yield strength and utilization of the largest element-centroid stress.
    """
    best = {"max_von_mises_Pa": 0.0}
    for k, fb in enumerate(model.flex):
        S = fb.stress_recovery_matrix()  # (n_e*6, n_q)
        q = ds[f"beam{k}_q"].values
        sig = (q @ S.T).reshape(q.shape[0], -1, 6)
        vm = von_mises(sig)
        i, e = np.unravel_index(int(np.argmax(vm)), vm.shape)
        if vm[i, e] > best["max_von_mises_Pa"]:
            best = {
                "max_von_mises_Pa": float(vm[i, e]),
                "beam": ["left", "right"][k],
                "element": int(e),
                "location_m": [float(v) for v in fb.element_centroids[e]],
                "time_s": float(ds["t"].values[i]),
                "yield_strength_Pa": fb.yield_strength,
                "utilization": float(vm[i, e] / fb.yield_strength),
                "method": "element-centroid stresses of the Craig-Bampton basis (modal file cb_modal_stress)",
            }
    return best


def summarize(sub: MultibodySubsystem, ds: xr.Dataset, coupling: str) -> dict[str, Any]:
    """Key scalars of a run for ``summary.json``.

    Parameters
    ----------
    sub
        The subsystem after its run (model, step count, wall time of the integration).
    ds
        Its series (:meth:`~spreadsim.multibody.subsystem.MultibodySubsystem.collect`).
    coupling
        How the concrete's loads entered: ``"none"``, ``"oneway"`` or ``"twoway"``.

    Returns
    -------
    dict
        The JSON of the run's :class:`~spreadsim.summaries.MultibodySummary`: peak sway,
        wheel and cart-wheel forces, motor torques, beam deflection and stress, timings, the
        run's energy account (``energy_balance``), its checks (``checks``: energy balance and
        bounded response, :mod:`spreadsim.multibody.checks`, as records) and provenance.
    """
    m = sub.model
    t = ds["t"].values
    t_end = float(t[-1]) if len(t) else 0.0
    out: dict[str, Any] = {
        "model": "multibody (exudyn)",
        "exudyn_version": _exudyn_version(),
        "beams": m.beams,
        "hanger": m.hanger,
        "coupling": coupling,
        "t_end_s": t_end,
        "time_step_s": sub.scenario.multibody.time_step,
        "n_steps": sub.n_steps,
        "timing_s": {"integration": sub.wall_time},
        "real_time_factor": t_end / sub.wall_time if sub.wall_time > 0 else None,
        "real_time_factor_note": "simulated time / wall time of the integration (>1: faster than real time)",
        "n_ode2": int(m.mbs.systemData.ODE2Size()),
        "peak_theta_x_rad": float(np.abs(ds["theta_x"].values).max()),
        "peak_theta_y_rad": float(np.abs(ds["theta_y"].values).max()),
        "peak_hopper_sway_m": float(np.hypot(ds["sway_x"].values, ds["sway_y"].values).max()),
        "final_trolley_x_m": float(ds["trolley_x"].values[-1]),
        "min_wheel_force_N": float(ds["wheel_force_z"].values.min()),
        "wheel_lift_off": bool(ds["wheel_force_z"].values.min() <= 0.0),
        "wheel_lift_off_time_s": float(
            (ds["wheel_force_z"].values <= 0.0).any(axis=1).sum() * sub.scenario.simulation.output_dt
        ),
        "wheel_lift_off_note": "samples with a wheel's normal force <= 0 (unilateral contact: 0 = lifted; bilateral: < 0 would be tension)",
        "min_cart_wheel_force_N": float(ds["cart_wheel_force_z"].values.min()),
        "max_cart_wheel_force_N": float(ds["cart_wheel_force_z"].values.max()),
        "cart_wheel_lift_off": bool(ds["cart_wheel_force_z"].values.min() <= 0.0),
    }
    if "motor_torque" in ds:
        out["max_motor_torque_Nm"] = {
            str(n): float(np.abs(ds["motor_torque"].sel(motor=n).values).max()) for n in ds["motor"].values
        }
        out["max_rack_force_N"] = {
            str(n): float(np.abs(ds["rack_force"].sel(motor=n).values).max()) for n in ds["motor"].values
        }
    else:
        out["max_motor_torque_Nm"] = {}
    if "rail_deflection" in ds:
        uz = ds["rail_deflection"].values
        i, b, s = np.unravel_index(int(np.argmin(uz)), uz.shape)
        out["max_beam_deflection_m"] = float(-uz[i, b, s])
        out["max_beam_deflection_position_m"] = float(ds["station_x"].values[s])
        out["max_beam_deflection_beam"] = ["left", "right"][b]
        out["max_beam_deflection_time_s"] = float(t[i])
        out["stress"] = beam_stress(m, ds)
        out["max_stress_Pa"] = out["stress"]["max_von_mises_Pa"]
    else:
        out["max_beam_deflection_m"] = 0.0
        out["max_beam_deflection_position_m"] = None
        out["max_stress_Pa"] = None
    balance = multibody_energy_balance(sub, sub.energy_sensors)
    out["energy_balance"] = balance.summary() if isinstance(balance, EnergyBalance) else {"not_evaluated": balance}
    out["checks"] = run_checks(sub, ds, balance)
    out["provenance"] = provenance(sub.scenario, model="multibody", exudyn=_exudyn_version())
    return out


def _exudyn_version() -> str:
    import exudyn

    return str(exudyn.__version__)
