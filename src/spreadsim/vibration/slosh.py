"""Sloshing concrete in the linear models: the equivalent spring-mass slosh modes
coupled to the hopper.

Every model of the spreader carries the concrete as part of the hopper's rigid mass
``m`` (the paper's particle). The equivalent mechanical model of a rectangular tank
(linear potential theory, :mod:`spreadsim.slosh.equivalent`) splits the liquid into a
rigid part and one oscillator per slosh mode: mass ``m_n``, frequency
``ω_n² = g k_n tanh(k_n h)``, damping ``ζ_n``. With ``η_n`` the displacement of
oscillator n relative to the hopper along its axis and ``J`` the row of the hopper's
position along that axis (``hopper_x = J q``), the kinetic energy of the concrete is

    ½ (m − Σ m_n) |J q̇|² + Σ ½ m_n (J q̇ + η̇_n)²,

so the augmented mass matrix is ``[[M, m_n Jᵀ], [m_n J, m_n]]``, the oscillators add
``k_n = m_n ω_n²`` and ``c_n = 2 ζ_n m_n ω_n`` on their own coordinates, and gravity
acts on the whole mass as before (the oscillators move horizontally with the hopper,
so the pendulum's gravity stiffness is that of the total mass). The same augmentation
serves every model whose outputs include the hopper's ``hopper_x`` / ``hopper_y``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.linear.system import SecondOrderSystem
from spreadsim.scenario import Scenario, ScenarioError

if TYPE_CHECKING:
    from spreadsim.slosh.calibrate import CalibratedSloshModel
    from spreadsim.slosh.equivalent import EquivalentSloshModel

__all__ = ["with_slosh", "SLOSH_PART", "slosh_model_source", "SOURCE_THEORY", "SOURCE_CALIBRATION"]

#: ``slosh_model_source`` of a system whose slosh modes are potential theory with ``slosh.rom_damping_ratio``
SOURCE_THEORY = "potential theory, damping slosh.rom_damping_ratio"
#: ... and of one calibrated on a CFD run (frequencies and damping ratios from the fit)
SOURCE_CALIBRATION = "CFD calibration"

#: part name of the oscillating concrete in the energy tables
SLOSH_PART = "sloshing concrete"


def _pad(a: np.ndarray, n_new: int) -> np.ndarray:
    out = np.zeros((a.shape[0] + n_new, a.shape[1] + n_new))
    out[: a.shape[0], : a.shape[1]] = a
    return out


def slosh_model_source(system: SecondOrderSystem) -> dict[str, Any]:
    """Which slosh model :func:`with_slosh` coupled into ``system`` (for a summary).

    Returns ``{"source": ..., "reason": ...}``: ``source`` is :data:`SOURCE_CALIBRATION`
    (frequencies and damping ratios of a CFD calibration), :data:`SOURCE_THEORY`
    (potential theory and ``slosh.rom_damping_ratio``) or ``"none"`` (no slosh modes);
    ``reason`` says why a given calibration was not used (else None).
    """
    op = system.operating_point
    return {"source": op.get("slosh_model_source", "none"), "reason": op.get("slosh_model_reason")}


def _hopper_rows(system: SecondOrderSystem) -> dict[str, int]:
    """Output row of ``hopper_x`` / ``hopper_y`` per horizontal axis the system has (positions only)."""
    axes = "".join(a for a in "xy" if f"hopper_{a}" in system.outputs)
    if not axes:
        raise ValueError("with_slosh: the system has no hopper_x / hopper_y output to couple the slosh modes to")
    rows = {a: system.outputs.index(f"hopper_{a}") for a in axes}
    for a, r in rows.items():
        if np.any(system.Cv[r]) or np.any(system.Ca[r]):
            raise ValueError(f"with_slosh: output hopper_{a} is not a position (it has velocity or acceleration terms)")
    return rows


def _equivalent_model(
    scenario: Scenario, axes: str, n_modes: int, calibration: CalibratedSloshModel | None
) -> tuple[EquivalentSloshModel, str, str | None]:
    """The equivalent slosh model, its source (:data:`SOURCE_CALIBRATION` or :data:`SOURCE_THEORY`)
    and why a given calibration was not used or is doubtful (None: no remark)."""
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    if calibration is not None:
        try:
            eq = EquivalentSloshModel.from_calibration(calibration, scenario, axes=axes, n_modes=n_modes)
            return (
                eq,
                SOURCE_CALIBRATION,
                None if calibration.acceptable else f"calibration used, but: {calibration.reason}",
            )
        except ValueError as exc:
            return (
                EquivalentSloshModel.from_scenario(scenario, n_modes=n_modes, axes=axes),
                SOURCE_THEORY,
                f"calibration not used: {exc}",
            )
    return EquivalentSloshModel.from_scenario(scenario, n_modes=n_modes, axes=axes), SOURCE_THEORY, None


def _sloshing_masses(
    system: SecondOrderSystem, scenario: Scenario, eq: EquivalentSloshModel, axes: str
) -> dict[str, float]:
    """Sloshing mass per axis [kg]; refused when it exceeds the hopper's mass."""
    per_axis = {a: float(sum(md.mass for md in eq.modes if md.axis == a)) for a in axes}
    sloshing = max(per_axis.values())
    hopper_mass = float(system.operating_point.get("hopper_mass_kg", scenario.machine.hopper.mass))
    if sloshing > hopper_mass:
        raise ScenarioError(
            "machine.hopper.mass",
            f"the sloshing concrete ({sloshing:.0f} kg along one axis) exceeds the hopper "
            f"mass ({hopper_mass:.0f} kg); raise it or lower the fill, or set vibration.slosh_modes = 0",
        )
    return per_axis


@dataclass
class _SloshTerms:
    """What the oscillators add, in the augmented coordinates (``n`` old + one per mode)."""

    rigid_share: np.ndarray  # the oscillators' mass taken out of the hopper's rigid motion
    slosh_mass: np.ndarray
    slosh_k: np.ndarray
    slosh_c: np.ndarray
    force_rows: dict[
        str, tuple[np.ndarray, np.ndarray]
    ]  # per axis: stiffness and damping rows of the force on the hopper
    names: list[str]  # of the new coordinates


def _slosh_terms(system: SecondOrderSystem, eq: EquivalentSloshModel, rows: dict[str, int], g: float) -> _SloshTerms:
    """Mass, stiffness and damping of every slosh oscillator coupled to the hopper row ``J``:
    ``m_n (J q̇ + η̇_n)²`` kinetic energy, ``k_n = m_n ω_n²``, ``c_n = 2 ζ_n m_n ω_n``."""
    n, k_new = system.n, len(eq.modes)
    size = n + k_new
    terms = _SloshTerms(
        np.zeros((size, size)),
        np.zeros((size, size)),
        np.zeros((size, size)),
        np.zeros((size, size)),
        {a: (np.zeros(size), np.zeros(size)) for a in rows},
        [],
    )
    for j, md in enumerate(eq.modes):
        i = n + j
        J = np.zeros(size)
        J[:n] = system.Cd[rows[md.axis]]
        v = J.copy()
        v[i] = 1.0
        omega = md.omega(g, eq.fill_height)
        terms.rigid_share += md.mass * np.outer(J, J)
        terms.slosh_mass += md.mass * np.outer(v, v)
        terms.slosh_k[i, i] = md.mass * omega**2
        terms.slosh_c[i, i] = 2.0 * md.damping_ratio * md.mass * omega
        terms.names.append(f"slosh_{md.axis}{md.order}")
        terms.force_rows[md.axis][0][i] = terms.slosh_k[i, i]
        terms.force_rows[md.axis][1][i] = terms.slosh_c[i, i]
    return terms


def _slosh_parts(
    system: SecondOrderSystem, terms: _SloshTerms, k_new: int
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The system's energy parts padded, with the sloshing concrete as a part of its own
    (no mass parts when the system has no ``hopper`` part to take its mass from)."""

    def padded(parts: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {name: _pad(p, k_new) for name, p in parts.items()}

    mass_parts = padded(system.mass_parts)
    if "hopper" in mass_parts:
        mass_parts["hopper"] = mass_parts["hopper"] - terms.rigid_share
        mass_parts[SLOSH_PART] = terms.slosh_mass
    else:
        mass_parts = {}
    stiffness_parts = padded(system.stiffness_parts)
    damping_parts = padded(system.damping_parts)
    if stiffness_parts:
        stiffness_parts[SLOSH_PART] = terms.slosh_k
    if damping_parts:
        damping_parts[SLOSH_PART] = terms.slosh_c
    return mass_parts, stiffness_parts, damping_parts


def with_slosh(
    system: SecondOrderSystem, scenario: Scenario, n_modes: int, calibration: CalibratedSloshModel | None = None
) -> SecondOrderSystem:
    """``system`` with ``n_modes`` slosh modes per horizontal axis coupled to its hopper.

    Parameters
    ----------
    system
        A linear model with hopper position outputs ``hopper_x`` (and ``hopper_y``).
    scenario
        Hopper geometry, fill, concrete density, gravity and ``slosh.rom_damping_ratio``.
    n_modes
        Slosh modes per axis (the antisymmetric modes 1, 3, 5, ...); 0 returns ``system``.
    calibration
        Equivalent model calibrated on a CFD run of this hopper
        (:func:`spreadsim.slosh.calibrate.calibrate`, ``slosh_model.json``): its X-mode
        frequencies and damping ratios replace potential theory and
        ``slosh.rom_damping_ratio`` (Y modes: potential theory with the mode-1 damping, see
        :meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.from_calibration`).
        ``None``, a run that could not be calibrated, or a calibration of another hopper
        geometry or fill (e.g. the fill variations of the vibration stage): potential
        theory with ``slosh.rom_damping_ratio``, as without it. Which was used is in the
        operating point (:func:`slosh_model_source`).

    Returns
    -------
    SecondOrderSystem
        With coordinates ``slosh_x1``, ``slosh_x3``, ... [m] (relative to the hopper) and
        outputs ``slosh_force_x`` / ``slosh_force_y`` [N] (the oscillators' force on the
        hopper).

    Raises
    ------
    ValueError
        If the system has no hopper position output or the sloshing mass exceeds the
        hopper mass.
    """
    if n_modes == 0:
        return system
    rows = _hopper_rows(system)
    axes = "".join(rows)
    eq, source, reason = _equivalent_model(scenario, axes, n_modes, calibration)
    modes_per_axis = len(eq.modes) // len(axes)
    g = scenario.environment.gravity
    n, k_new = system.n, len(eq.modes)
    per_axis = _sloshing_masses(system, scenario, eq, axes)
    terms = _slosh_terms(system, eq, rows, g)
    M = _pad(system.M, k_new) - terms.rigid_share + terms.slosh_mass
    K, C = _pad(system.K, k_new) + terms.slosh_k, _pad(system.C, k_new) + terms.slosh_c
    units = dict(system.units) | dict.fromkeys(terms.names, "m") | {f"slosh_force_{a}": "N" for a in axes}

    def pad_rows(a: np.ndarray) -> np.ndarray:
        return np.hstack([a, np.zeros((a.shape[0], k_new))])

    mass_parts, stiffness_parts, damping_parts = _slosh_parts(system, terms, k_new)
    pad_vector = np.zeros(k_new)  # a rigid translation leaves the concrete at rest relative to the hopper
    operating = dict(system.operating_point)
    operating.update({
        "slosh_modes_per_axis": modes_per_axis, "slosh_model_source": source, "slosh_model_reason": reason,
        **{f"sloshing_mass_{a}_kg": m for a, m in per_axis.items()},
        **{f"slosh_{md.axis}{md.order}_hz": md.omega(g, eq.fill_height) / (2.0 * math.pi) for md in eq.modes},
    })  # fmt: skip
    return SecondOrderSystem(
        M=M,
        C=C,
        K=K,
        B=np.vstack([system.B, np.zeros((k_new, len(system.inputs)))]),
        Bv=None if system.Bv is None else np.vstack([system.Bv, np.zeros((k_new, len(system.inputs)))]),
        Du=None if system.Du is None else np.vstack([system.Du, np.zeros((len(axes), len(system.inputs)))]),
        coordinates=tuple(system.coordinates) + tuple(terms.names),
        inputs=system.inputs,
        outputs=tuple(system.outputs) + tuple(f"slosh_force_{a}" for a in axes),
        Cd=np.vstack([pad_rows(system.Cd)] + [terms.force_rows[a][0] for a in axes]),
        Cv=np.vstack([pad_rows(system.Cv)] + [terms.force_rows[a][1] for a in axes]),
        Ca=np.vstack([pad_rows(system.Ca)] + [np.zeros(n + k_new) for _ in axes]),
        units=units,
        operating_point=operating,
        mass_parts=mass_parts,
        damping_parts=damping_parts,
        stiffness_parts=stiffness_parts,
        rigid_directions={d: np.concatenate([r, pad_vector]) for d, r in system.rigid_directions.items()},
    )
