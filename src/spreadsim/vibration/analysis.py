"""The whole vibration analysis of one linearized system, as a dataset and a summary.

``vibration_analysis`` is model-agnostic: it reads a :class:`SecondOrderSystem` and the
scenario's ``[vibration]`` settings, computes modes, effective masses, FRFs, modal
contributions, the output PSD, energy tables and (when given a way to simulate the
nonlinear model under a random input) the Welch check of the PSD. It logs (INFO) each
step as it starts (``rigid5: modes``): ``spreadsim run`` writes these into the stage
log, ``spreadsim vibration`` prints them.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from spreadsim.deprecation import renamed
from spreadsim.linear.frf import frequency_grid, frequency_response, modal_contributions, peak
from spreadsim.linear.modal_energy import modal_energy
from spreadsim.linear.modes import DampedModes, NormalModes, damped_modes, normal_modes
from spreadsim.linear.psd import (
    WelchEstimate,
    confidence_factors,
    interpolated_white_psd,
    random_force_table,
    response_psd,
    welch_psd,
)
from spreadsim.linear.statespace import StateSpaceModel, state_space, write_state_space
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.records import Check
from spreadsim.results import csv_column, write_csv, write_summary
from spreadsim.scenario import Scenario, ScenarioError, Vibration
from spreadsim.summaries import VibrationSummary

from .naming import NumberedMode, name_results

__all__ = [
    "VibrationResults",
    "VibrationSummary",
    "vibration_analysis",
    "input_psd_level",
    "RandomResponse",
    "RANDOM_INPUTS",
]

#: inputs a random force table can drive: table column of each hopper force component
RANDOM_INPUTS = {"F_hx": 0, "F_hy": 1, "F_hz": 2}

#: unit of the inputs whose white PSD is ``vibration.rail_psd`` (displacements: rail
#: profile, ground motion); every other input takes ``vibration.input_psd``
DISPLACEMENT_UNIT = "m"

#: smallest PSD, relative to its peak, at which Welch and linear PSD are compared
WELCH_DYNAMIC_RANGE = 1e-5

#: ``simulate(table) -> (fs [Hz], samples of psd_output)``: the nonlinear model's response
RandomResponse = Callable[[np.ndarray], tuple[float, np.ndarray]]

log = logging.getLogger(__name__)


@dataclass
class VibrationResults:
    """Everything the vibration stage writes (a :class:`~spreadsim.records.Result`).

    Attributes
    ----------
    system : SecondOrderSystem
    damped, normal : the complex and the undamped modes
    dataset : xarray.Dataset with FRF, PSD, modes, tables (units in attributes); with the
        frequency maps merged in: :meth:`to_xarray`
    summary : the key scalars of ``summary.json`` (:class:`~spreadsim.summaries.VibrationSummary`;
        given as its JSON dict, it is read into one)
    state_space : StateSpaceModel
    welch : WelchEstimate or None
    maps : frequency maps (``position``, ``fill``) when computed
    mode_files : writer of mode-shape files (ParaView) into a folder, returning the
        collection file; None when the model has no geometry (the analytic models)
    names, modes, normal_names, mode_rows : names of the damped modes
        (:class:`~spreadsim.vibration.naming.ModeNames`), their numbers, names and
        frequencies as every output gives them
        (:func:`~spreadsim.vibration.naming.numbered_modes`), the names of the normal
        modes, and the table of modes, set by :func:`~spreadsim.vibration.naming.name_results`
        (:func:`vibration_analysis` names the modes; the vibration stage names them again with the
        model's own description)
    sketch : the machine drawing whose displacement shows a mode
        (:class:`~spreadsim.vibration.sketch.MachineSketch`), None if not made
    """

    system: SecondOrderSystem
    damped: DampedModes
    normal: NormalModes
    dataset: xr.Dataset
    summary: VibrationSummary
    state_space: StateSpaceModel
    welch: WelchEstimate | None = None
    maps: dict[str, xr.Dataset] = field(default_factory=dict)
    mode_files: Callable[[Path], Path] | None = None
    names: Any = None
    modes: tuple[NumberedMode, ...] = ()
    normal_names: tuple[str, ...] = ()
    mode_rows: list[dict[str, Any]] = field(default_factory=list)
    sketch: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.summary, VibrationSummary):
            self.summary = VibrationSummary.from_json(self.summary)

    @property
    def checks(self) -> tuple[Check, ...]:
        """The analysis' checks (those of its summary; the vibration stage makes them)."""
        return self.summary.checks or ()

    def to_xarray(self) -> xr.Dataset:
        """The dataset with the frequency maps merged in (their frequencies and labels as
        ``<map>_map_frequency``, ``<map>_map_label`` over ``map_mode``): ``vibration.nc``."""
        ds = self.dataset
        for name, m in self.maps.items():
            ds = ds.merge(
                m.rename(
                    {
                        "natural_frequency": f"{name}_map_frequency",
                        "mode_label": f"{name}_map_label",
                        "normal_mode": "map_mode",
                    }
                )
            )
        return ds

    def write(self, folder: str | Path, scenario: Scenario | None = None) -> None:
        """Write ``vibration.nc`` (CF-1.10), CSV tables, the state-space files and ``summary.json`` into ``folder``.

        Mode numbers are 1-based everywhere: ``mode`` counts the complex (damped) modes
        of ``modes.csv`` and ``modal_energy.csv``, with the names and frequencies of
        :attr:`modes`; ``normal_mode`` the undamped normal modes of ``effective_mass.csv``
        (each with the ``complex_mode`` whose name it carries), ``map_mode`` the normal modes of
        the frequency maps.
        ``scenario``: the analysed scenario (named in ``vibration.nc``).
        """
        from spreadsim.results import write_netcdf

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        if not self.modes:
            name_results(self)
        ds = self.to_xarray()
        write_netcdf(
            ds,
            folder / "vibration.nc",
            command=f"vibration {self.summary.model or ''}".strip(),
            scenario=scenario,
            variables=_cf_table(ds, self.maps),
            title="spreadsim vibration analysis",
        )
        for name, table in (
            ("modes.csv", self.modes_table()),
            ("effective_mass.csv", self.effective_mass_table()),
            ("modal_energy.csv", self.energy_table()),
        ):
            write_csv(folder / name, {c: table[c].to_numpy() for c in table.columns}, fmt="%.15g")
        write_state_space(self.state_space, folder)
        write_summary(folder, self.summary.to_json())

    def modes_table(self) -> Any:
        """Damped modes: 1-based number ``mode``, name, label, kind, frequency, damping,
        eigenvalue (pandas DataFrame)."""
        import pandas as pd

        d = self.damped
        return pd.DataFrame(
            {
                "mode": [m.number for m in self.modes],
                "name": [m.name for m in self.modes],
                "label": d.labels,
                "kind": [m.kind for m in self.modes],
                "natural_frequency_Hz": [m.frequency_hz for m in self.modes],
                "damped_frequency_Hz": d.damped_frequencies_hz,
                "damping_ratio_1": d.damping_ratios,
                "eigenvalue_real_1/s": d.eigenvalues.real,
                "eigenvalue_imag_1/s": d.eigenvalues.imag,
            }
        )

    def effective_mass_table(self) -> Any:
        """Normal modes (1-based ``normal_mode``; ``complex_mode``: the number of the damped
        mode whose name it carries, empty for none) with effective mass [kg] per direction, its cumulative share
        and the participation factor of each input."""
        import pandas as pd

        n = self.normal
        twin = self.dataset["mode_of_normal_mode"].values
        data: dict[str, Any] = {
            "normal_mode": np.arange(1, len(n.labels) + 1),
            "complex_mode": np.array([int(k) if k > 0 else None for k in twin], dtype=object),
            "name": list(self.normal_names),
            "label": n.labels,
            "natural_frequency_Hz": n.frequencies_hz,
        }
        for d, m in n.effective_mass.items():
            total = m.sum()
            data[f"effective_mass_{d}_kg"] = m
            data[f"cumulative_{d}_percent"] = 100.0 * np.cumsum(m) / total if total > 0 else np.zeros_like(m)
        for j, u in enumerate(self.system.inputs):
            data[csv_column(f"participation_{u}", participation_unit(self.system.units.get(u, "")))] = n.participation[
                :, j
            ]
        return pd.DataFrame(data)

    def energy_table(self) -> Any:
        """Long table: mode, family, part, energy [J or J/cycle], share [%]."""
        import pandas as pd

        rows = []
        for family, (parts, table) in modal_energy(self.system, self.damped).items():
            totals = table.sum(axis=1)
            for k in range(table.shape[0]):
                for j, part in enumerate(parts):
                    share = 100.0 * table[k, j] / totals[k] if totals[k] > 0 else 0.0
                    rows.append(
                        {
                            "mode": self.modes[k].number,
                            "name": self.modes[k].name,
                            "label": self.damped.labels[k],
                            "family": family,
                            "part": part,
                            "energy_J": table[k, j],
                            "share_percent": share,
                        }
                    )
        return pd.DataFrame(rows)


def psd_unit(unit: str) -> str:
    """Unit of the power spectral density of a quantity in ``unit``: ``unit^2/Hz`` (a
    compound unit in parentheses)."""
    if not unit or unit == "1":
        return "1/Hz"
    return f"({unit})^2/Hz" if any(c in unit for c in " /^") else f"{unit}^2/Hz"


def participation_unit(input_unit: str) -> str:
    """Unit of the participation factor ``φᵀb`` of an input in ``input_unit``: the modal
    force ``φᵀb u`` is in N kg^-0.5 for mass-normalized shapes (any coordinates)."""
    return {"N": "kg^-0.5", "m": "kg^0.5/s^2"}.get(input_unit, f"N kg^-0.5/({input_unit})")


def _cf_table(ds: xr.Dataset, maps: dict[str, xr.Dataset]) -> dict[str, tuple[str, str]]:
    """Long names and units of the variables of ``vibration.nc`` that do not carry them."""
    table = {
        "mode": ("complex (damped) mode number, 1-based", "1"), "normal_mode": ("undamped normal mode number, 1-based", "1"),
        "map_mode": ("normal mode number of the frequency maps, 1-based", "1"),
        "coordinate": ("generalized coordinate", "1"), "output": ("output of the linear model", "1"),
        "input": ("input of the linear model", "1"), "output_units": ("unit of the output", "1"),
        "input_units": ("unit of the input", "1"), "frequency": ("frequency", "Hz"),
        "welch_frequency": ("frequency of the Welch estimate", "Hz"),
        "position": ("trolley position along the beams", "m"), "fill": ("hopper fill level (1: full)", "1"),
        "damped_frequency": ("damped natural frequency Im(λ)/2π of the complex mode", "Hz"),
        "damping_ratio": ("damping ratio -Re(λ)/|λ| of the complex mode", "1"),
        "mode_label": ("label of the complex mode", "1"),
        "mode_kind": ("kind of the complex mode (oscillatory, overdamped, rigid body)", "1"),
        "shape_real": ("real part of the complex mode shape (largest entry 1)", "1"),
        "shape_imag": ("imaginary part of the complex mode shape (largest entry 1)", "1"),
        "frf_real": ("real part of the frequency response H(output, input)", "(output unit)/(input unit)"),
        "frf_imag": ("imaginary part of the frequency response H(output, input)", "(output unit)/(input unit)"),
        "frf_magnitude": ("magnitude of the frequency response H(output, input)", "(output unit)/(input unit)"),
        "frf_phase": ("phase of the frequency response H(output, input)", "deg"),
        "normal_frequency": ("natural frequency of the undamped normal mode", "Hz"),
        "normal_label": ("label of the undamped normal mode", "1"),
        "participation_factor": ("participation factor φᵀb of each input in the normal mode (mass-normalized shapes)",
                                 "N kg^-0.5/(input unit)"),
    }  # fmt: skip
    for name in ds.data_vars:
        if str(name).startswith("effective_mass_"):
            table[str(name)] = (f"effective mass of the normal mode along {str(name)[len('effective_mass_') :]}", "kg")
        elif str(name).startswith("energy_share_"):
            family = str(name)[len("energy_share_") :]
            table[str(name)] = (f"share of each part in the {family} energy of the mode", "%")
    for name in ds.coords:
        if str(name).startswith("part_"):
            table[str(name)] = (f"part of the model in the {str(name)[len('part_') :]} energy", "1")
    for name in maps:
        table[f"{name}_map_frequency"] = (f"natural frequency of each normal mode vs {name}", "Hz")
        table[f"{name}_map_label"] = (f"label of each normal mode vs {name}", "1")
    return {k: v for k, v in table.items() if k in ds.variables}


def _input_output(system: SecondOrderSystem, settings: Vibration) -> tuple[int, int, int]:
    try:
        i = system.input_index(settings.frf_input)
    except KeyError as exc:
        raise ScenarioError("vibration.frf_input", str(exc.args[0])) from None
    try:
        o = system.output_index(settings.frf_output)
    except KeyError as exc:
        raise ScenarioError("vibration.frf_output", str(exc.args[0])) from None
    try:
        op = system.output_index(settings.psd_output)
    except KeyError as exc:
        raise ScenarioError("vibration.psd_output", str(exc.args[0])) from None
    return i, o, op


def input_psd_level(system: SecondOrderSystem, settings: Vibration, input_name: str) -> float:
    """White input PSD level ``S₀`` of input ``input_name`` [input unit²/Hz].

    ``settings.rail_psd`` [m²/Hz] for displacement inputs (unit m: rail profile,
    ground motion), ``settings.input_psd`` [N²/Hz] for the others.
    """
    return settings.rail_psd if system.units.get(input_name) == DISPLACEMENT_UNIT else settings.input_psd


def _variance_shares(
    contrib: np.ndarray, direct: np.ndarray, total: np.ndarray, s_u: np.ndarray, f: np.ndarray
) -> tuple[np.ndarray, float, float]:
    """Share of each mode in the output variance: ``Re∫H_k H̄ S_u df / ∫|H|² S_u df``.

    The shares of all modes and of the direct term (``D + iωE`` over frequency) sum
    to 1 exactly, because ``Σ_k H_k + D + iωE = H``; a mode may have a small
    negative share (it cancels part of another mode's response).
    """
    weights = np.conj(total) * s_u
    variance = float(np.trapezoid(np.abs(total) ** 2 * s_u, f))
    shares = np.array([float(np.trapezoid(np.real(c * weights), f)) for c in contrib]) / variance
    direct_share = float(np.trapezoid(np.real(direct * weights), f)) / variance
    return shares, direct_share, variance


#: Damping ratio at or below which an oscillatory mode is treated as undamped.
UNDAMPED_RATIO = 1e-6


def _frf_peak(damped: DampedModes, f: np.ndarray, magnitude: np.ndarray) -> tuple[float, float, list[int], str | None]:
    """Peak ``(frequency, |H|)`` of the FRF on the grid, the undamped oscillatory modes, and a
    note when the peak is one of them (its magnitude is then NaN: unbounded at resonance)."""
    f_peak, h_peak = peak(f, magnitude)
    undamped = [i for i in damped.oscillatory if damped.damping_ratios[i] <= UNDAMPED_RATIO]
    note = None
    if undamped:
        near = min(undamped, key=lambda i: abs(damped.frequencies_hz[i] - f_peak))
        if abs(damped.frequencies_hz[near] - f_peak) <= 0.01 * damped.frequencies_hz[near]:
            note = (
                f"the largest response is at the undamped mode {near + 1} "
                f"({damped.frequencies_hz[near]:.4g} Hz): unbounded at resonance without damping "
                f"(|H| {h_peak:.3g} on the grid only measures its distance from the pole)"
            )
            h_peak = float("nan")
    return f_peak, h_peak, undamped, note


@dataclass(frozen=True)
class _OutputPsd:
    """The PSD of the PSD output under the white input, and its variance by mode."""

    level: float  # white input PSD level S₀
    s_u: np.ndarray  # input PSD on the frequency grid
    s_y: np.ndarray  # output PSD on the frequency grid
    shares: np.ndarray  # share of each mode in the variance
    direct_share: float
    variance: float  # over the whole band of the interpolated input
    variance_band: float  # over the frequency grid only


@dataclass(frozen=True)
class _Analysed:
    """What the analysis of one system found, for the dataset and the summary: its modes,
    the FRF ``H`` on the grid ``f`` and the modal contributions to its FRF output, the
    output PSD, and the indices of the FRF input and output and of the PSD output."""

    system: SecondOrderSystem
    damped: DampedModes
    normal: NormalModes
    f: np.ndarray
    H: np.ndarray
    contrib: np.ndarray
    psd: _OutputPsd
    i_in: int
    i_out: int
    i_psd: int


def _output_psd(
    system: SecondOrderSystem,
    settings: Vibration,
    damped: DampedModes,
    f: np.ndarray,
    H: np.ndarray,
    i_in: int,
    i_psd: int,
) -> _OutputPsd:
    """Output PSD on the grid ``f`` and the output variance with its modal shares."""
    level = input_psd_level(system, settings, system.inputs[i_in])
    s_u = interpolated_white_psd(f, level, settings.random_dt)
    s_y = response_psd(H[:, i_psd, i_in], s_u)
    # the variance needs the whole band of the interpolated input, far past f_max
    f_wide = np.unique(np.concatenate([f, np.geomspace(settings.f_min, 4.0 / settings.random_dt, 4000)]))
    s_u_wide = interpolated_white_psd(f_wide, level, settings.random_dt)
    c_wide, d_wide = modal_contributions(system, damped, f_wide, i_psd, i_in)
    # the modal sum is the FRF (to round-off) and far cheaper than solving at each frequency
    H_wide = c_wide.sum(axis=0) + d_wide
    shares, direct_share, variance = _variance_shares(c_wide, d_wide, H_wide, s_u_wide, f_wide)
    return _OutputPsd(level, s_u, s_y, shares, direct_share, variance, float(np.trapezoid(s_y, f)))


def _random_check_skipped(system: SecondOrderSystem, in_name: str) -> str | None:
    """Why the time-domain check cannot run for input ``in_name`` (None: it can)."""
    if in_name in RANDOM_INPUTS:
        return None
    if system.units.get(in_name) == DISPLACEMENT_UNIT:
        return (
            f"input {in_name} is a rail/ground displacement: the nonlinear models take no rail-profile history, "
            "so the time-domain Welch check runs only for hopper-force inputs (F_hx, F_hy, F_hz)"
        )
    return f"input {in_name} cannot be given as a hopper force table"


def _welch_check(
    system: SecondOrderSystem,
    settings: Vibration,
    random_response: RandomResponse,
    i_in: int,
    i_psd: int,
    psd: _OutputPsd,
) -> tuple[WelchEstimate, dict[str, Any]]:
    """Simulate the nonlinear model under a random hopper-force history and compare the Welch
    PSD of its output with the linear model's PSD (99 % confidence band, variances)."""
    table = random_force_table(
        settings.random_duration,
        settings.random_dt,
        psd.level,
        settings.random_seed,
        RANDOM_INPUTS[system.inputs[i_in]],
    )
    fs, signal = random_response(table)
    # drop the start-up transient: one Welch segment
    signal = signal[int(settings.welch_segment * fs) :]
    welch = welch_psd(signal, fs, settings.welch_segment)
    lo_f = max(settings.f_min, 2.0 / settings.welch_segment)
    hi_f = min(settings.f_max, 0.25 / settings.random_dt)
    band = (welch.frequencies_hz >= lo_f) & (welch.frequencies_hz <= hi_f)
    fw = welch.frequencies_hz[band]
    predicted = response_psd(
        frequency_response(system, fw)[:, i_psd, i_in], interpolated_white_psd(fw, psd.level, settings.random_dt)
    )
    # Hann-window leakage of a Welch estimate floors it ~5 decades below the
    # spectrum's peak: compare only where the prediction is above that floor.
    significant = predicted >= WELCH_DYNAMIC_RANGE * predicted.max()
    fw, predicted = fw[significant], predicted[significant]
    band[band] = significant
    lo, hi = confidence_factors(welch.dof, 0.99)
    ratio = welch.psd[band] / predicted
    outside = float(np.mean((predicted < welch.psd[band] * lo) | (predicted > welch.psd[band] * hi)))
    variance_signal = float(np.var(signal))
    variance_welch = float(np.trapezoid(welch.psd, welch.frequencies_hz))
    return welch, {
        "performed": True,
        "bins_compared": int(band.sum()),
        "duration_s": settings.random_duration,
        "segments": welch.segments,
        "dof": welch.dof,
        "band_hz": [lo_f, hi_f],
        "fraction_outside_99pct_band": outside,
        "mean_log_ratio": float(np.mean(np.log(ratio))),
        "variance_signal": variance_signal,
        "variance_welch_integral": variance_welch,
        "parseval_error": abs(variance_welch - variance_signal) / variance_signal,
        "variance_linear_model": psd.variance,
        "variance_ratio_linear_to_signal": psd.variance / variance_signal,
    }


def _dataset(a: _Analysed, energy: dict[str, Any]) -> xr.Dataset:
    """Modes, FRF, modal FRF contributions, PSDs, participation, effective masses and energy shares."""
    system, damped, normal, f, H, contrib, psd = a.system, a.damped, a.normal, a.f, a.H, a.contrib, a.psd
    i_in, i_out, i_psd = a.i_in, a.i_out, a.i_psd
    units = system.units
    in_name, out_name, psd_name = system.inputs[i_in], system.outputs[i_out], system.outputs[i_psd]
    n_modes = len(damped.kinds)
    ds = xr.Dataset(
        {
            "natural_frequency": (
                "mode",
                damped.frequencies_hz,
                {"units": "Hz", "long_name": "undamped natural frequency |λ|/2π of the complex mode"},
            ),
            "damped_frequency": ("mode", damped.damped_frequencies_hz, {"units": "Hz"}),
            "damping_ratio": ("mode", damped.damping_ratios, {"units": "1"}),
            "mode_label": ("mode", np.array(damped.labels, dtype=str)),
            "mode_kind": ("mode", np.array(damped.kinds, dtype=str)),
            "shape_real": (("coordinate", "mode"), damped.shapes.real),
            "shape_imag": (("coordinate", "mode"), damped.shapes.imag),
            "frf_real": (("frequency", "output", "input"), H.real),
            "frf_imag": (("frequency", "output", "input"), H.imag),
            "frf_magnitude": (("frequency", "output", "input"), np.abs(H)),
            "frf_phase": (("frequency", "output", "input"), np.degrees(np.angle(H)), {"units": "deg"}),
            "modal_frf_magnitude": (
                ("mode", "frequency"),
                np.abs(contrib),
                {
                    "units": f"{units.get(out_name, '')}/{units.get(in_name, '')}",
                    "long_name": f"|contribution of each mode to H({out_name}/{in_name})|",
                },
            ),
            "input_psd": (
                "frequency",
                psd.s_u,
                {"units": psd_unit(units.get(in_name, "")), "long_name": f"power spectral density of {in_name}"},
            ),
            "output_psd": (
                "frequency",
                psd.s_y,
                {"units": psd_unit(units.get(psd_name, "")), "long_name": f"PSD of {psd_name} from the linear model"},
            ),
            "variance_share": (
                "mode",
                psd.shares,
                {"units": "1", "long_name": f"share of each mode in the variance of {psd_name}"},
            ),
            "normal_frequency": ("normal_mode", normal.frequencies_hz, {"units": "Hz"}),
            "normal_label": ("normal_mode", np.array(normal.labels, dtype=str)),
            "participation_factor": (("normal_mode", "input"), normal.participation),
        },
        coords={
            "mode": np.arange(1, n_modes + 1),
            "normal_mode": np.arange(1, system.n + 1),
            "coordinate": list(system.coordinates),
            "output": list(system.outputs),
            "input": list(system.inputs),
            "output_units": ("output", [units.get(o, "") or "1" for o in system.outputs]),
            "input_units": ("input", [units.get(i, "") or "1" for i in system.inputs]),
            "frequency": ("frequency", f, {"units": "Hz"}),
        },
    )
    for d, m in normal.effective_mass.items():
        ds[f"effective_mass_{d}"] = ("normal_mode", m, {"units": "kg"})
    for family, (parts, table) in energy.items():
        totals = table.sum(axis=1, keepdims=True)
        share = np.divide(100.0 * table, totals, out=np.zeros_like(table), where=totals > 0)
        ds[f"energy_share_{family}"] = (("mode", f"part_{family}"), share, {"units": "%"})
        ds = ds.assign_coords({f"part_{family}": list(parts)})
    return ds


def _with_welch(
    ds: xr.Dataset,
    system: SecondOrderSystem,
    settings: Vibration,
    welch: WelchEstimate,
    psd: _OutputPsd,
    i_in: int,
    i_psd: int,
) -> xr.Dataset:
    """``ds`` with the Welch PSD of the simulated output and the linear PSD at its frequencies."""
    psd_name = system.outputs[i_psd]
    unit = psd_unit(system.units.get(psd_name, ""))
    ds["welch_psd"] = ("welch_frequency", welch.psd, {"units": unit, "long_name": f"Welch PSD of simulated {psd_name}"})
    fw = welch.frequencies_hz
    fw_safe = np.where(fw > 0, fw, fw[1] if len(fw) > 1 else 1.0)
    linear = response_psd(
        frequency_response(system, fw_safe)[:, i_psd, i_in],
        interpolated_white_psd(fw_safe, psd.level, settings.random_dt),
    )
    ds["welch_linear_psd"] = (
        "welch_frequency",
        linear,
        {"units": unit, "long_name": f"PSD of {psd_name} from the linear model at the Welch frequencies"},
    )
    ds = ds.assign_coords(welch_frequency=("welch_frequency", fw, {"units": "Hz"}))
    lo, hi = confidence_factors(welch.dof, 0.99)
    ds.attrs.update(welch_confidence_lo=lo, welch_confidence_hi=hi, welch_dof=welch.dof)
    return ds


def _summary(a: _Analysed, settings: Vibration, peak_at: tuple[float, float], check: dict[str, Any]) -> dict[str, Any]:
    """Key scalars for ``summary.json`` (without timing, undamped-mode notes)."""
    system, damped, normal, f, psd = a.system, a.damped, a.normal, a.f, a.psd
    i_in, i_out, i_psd = a.i_in, a.i_out, a.i_psd
    units = system.units
    in_name, out_name, psd_name = system.inputs[i_in], system.outputs[i_out], system.outputs[i_psd]
    osc = damped.oscillatory
    n_modes = len(damped.kinds)
    return {
        "operating_point": system.operating_point,
        "frequencies_hz": [float(v) for v in damped.frequencies_hz[osc]],
        "damping_ratios": [float(v) for v in damped.damping_ratios[osc]],
        "mode_labels": [damped.labels[i] for i in osc],
        "non_oscillatory_modes": [
            {"mode": i + 1, "label": damped.labels[i], "eigenvalue_1/s": float(damped.eigenvalues[i].real)}
            for i in range(n_modes)
            if damped.kinds[i] != "oscillatory"
        ],
        "normal_frequencies_hz": [float(v) for v in normal.frequencies_hz],
        "normal_mode_labels": list(normal.labels),
        "effective_mass_total_kg": {d: float(m.sum()) for d, m in normal.effective_mass.items()},
        "frf_input": in_name,
        "frf_output": out_name,
        "frf_peak_frequency_hz": peak_at[0],
        "frf_peak_magnitude": peak_at[1],
        "frf_peak_unit": f"{units.get(out_name, '')}/{units.get(in_name, '')}",
        "psd_output": psd_name,
        "input_psd_level": psd.level,
        "input_psd_unit": psd_unit(units.get(in_name, "")),
        "psd_output_rms": float(np.sqrt(psd.variance)),
        "psd_output_rms_in_frf_band": float(np.sqrt(psd.variance_band)),
        "psd_output_unit": units.get(psd_name, ""),
        "variance_share_by_mode": [
            {"mode": k + 1, "label": damped.labels[k], "share": float(psd.shares[k])} for k in range(n_modes)
        ],
        "variance_share_direct": psd.direct_share,
        "modal_condition_number": damped.condition,
        "random_response_check": check,
        "frequency_range_hz": [settings.f_min, settings.f_max],
        "n_frequencies": int(len(f)),
        # the modes' names and tables: set by spreadsim.vibration.naming.name_results
        "mode_names": [],
        "analysis_band_hz": float(settings.f_max),
        "mode_table": [],
        "modes_above_band": {},
    }


def _log_step(label: str, step: str) -> None:
    """Log (INFO) that the analysis of ``label`` starts ``step``: ``"rigid5: modes"``."""
    if label:
        log.info("%s: %s", label, step)
    else:
        log.info("%s", step)


def vibration_analysis(
    system: SecondOrderSystem,
    settings: Vibration | None = None,
    *,
    random_response: RandomResponse | None = None,
    label: str = "",
) -> VibrationResults:
    """Vibration analysis of ``system`` with the scenario's ``[vibration]`` settings.

    Parameters
    ----------
    system
        Linearized model: from :func:`~spreadsim.lagrange.linearize.linearize`, or built
        from plain matrices (:class:`~spreadsim.linear.system.SecondOrderSystem`).
    settings
        ``scenario.vibration``; None: the defaults of the ``[vibration]`` section.
    random_response
        Simulates the (nonlinear) model under a hopper-force table and returns the
        sampled ``psd_output``; enables the Welch check of the PSD for hopper-force
        inputs (:data:`RANDOM_INPUTS`). ``None`` skips it.
    label
        What the INFO log message of each step calls the system (the model's name:
        ``"rigid5: modes"``); empty: the step alone.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.load_scenario(None)
    >>> result = spreadsim.vibration_analysis(spreadsim.linearize("rigid5", scenario))
    >>> [round(float(f), 3) for f in result.normal.frequencies_hz[1:3]]  # sway X, sway Y [Hz]
    [0.446, 0.965]
    """
    settings = settings if settings is not None else Vibration()
    t0 = time.perf_counter()
    i_in, i_out, i_psd = _input_output(system, settings)
    _log_step(label, "modes")
    damped = damped_modes(system)
    normal = normal_modes(system)
    _log_step(label, "frequency response")
    f = frequency_grid(settings.f_min, settings.f_max, settings.n_frequencies, damped)
    H = frequency_response(system, f)
    contrib, _ = modal_contributions(system, damped, f, i_out, i_in)
    f_peak, h_peak, undamped, peak_note = _frf_peak(damped, f, np.abs(H[:, i_out, i_in]))
    notes: dict[str, str] = {} if peak_note is None else {"frf_peak_magnitude": peak_note}

    _log_step(label, "power spectral density")
    psd = _output_psd(system, settings, damped, f, H, i_in, i_psd)
    welch = None
    check: dict[str, Any] = {"performed": False}
    if random_response is not None and settings.random_duration > 0:
        reason = _random_check_skipped(system, system.inputs[i_in])
        if reason is not None:
            check["reason"] = reason
        else:
            _log_step(label, f"random response ({settings.random_duration:g} s simulated)")
            welch, check = _welch_check(system, settings, random_response, i_in, i_psd, psd)

    _log_step(label, "tables")
    energy = modal_energy(system, damped)
    ss = state_space(system)
    analysed = _Analysed(system, damped, normal, f, H, contrib, psd, i_in, i_out, i_psd)
    ds = _dataset(analysed, energy)
    if welch is not None:
        ds = _with_welch(ds, system, settings, welch, psd, i_in, i_psd)
    ds.attrs.update({f"unit_{k}": v for k, v in system.units.items()})
    ds.attrs["frf_units"] = "H[output, input] in (unit of output)/(unit of input)"

    summary = _summary(analysed, settings, (f_peak, h_peak), check)
    summary["timing_s"] = {"analysis": time.perf_counter() - t0}
    if undamped:
        summary["undamped_modes"] = [
            {"mode": i + 1, "label": damped.labels[i], "frequency_hz": float(damped.frequencies_hz[i])}
            for i in undamped
        ]
        notes["psd_output_rms"] = notes["psd_output_rms_in_frf_band"] = (
            "undamped modes ("
            + ", ".join(f"mode {i + 1}" for i in undamped)
            + ") make the response variance to white noise unbounded"
        )
        summary["psd_output_rms"] = summary["psd_output_rms_in_frf_band"] = float("nan")
    if notes:
        summary["notes"] = notes
    results = VibrationResults(
        system=system,
        damped=damped,
        normal=normal,
        dataset=ds,
        summary=VibrationSummary(**summary),
        state_space=ss,
        welch=welch,
    )
    name_results(results)
    return results


#: the old name, for one release
analyse = renamed("spreadsim.vibration.analysis.analyse", vibration_analysis)
