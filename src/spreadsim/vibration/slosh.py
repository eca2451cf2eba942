"""Sloshing concrete in the linear models: the equivalent spring-mass slosh modes
coupled to the hopper in the hopper's own, tilting frame.

Every model of the spreader carries the concrete as part of the hopper's rigid mass
``m`` (the paper's particle, at the hopper centroid). The equivalent mechanical model of
a rectangular tank (linear potential theory, :mod:`spreadsim.slosh.equivalent`; Graham &
Rodriguez 1952, Dodge 2000 §3) splits the liquid into a rigid part and one oscillator per
slosh mode n: mass ``m_n``, frequency ``ω_n² = g k_n tanh(k_n h)``, damping ``ζ_n``. The
hopper hangs from one suspension point and tilts with its hanger (paper Fig. 3), so the
oscillators live in the hopper's frame and feel its effective acceleration, the tilt of
gravity included. Linear, per mode along axis ``a`` (x or y):

* tilt of the hopper about ``a``: ``θ_a = (hopper_a − suspension_a)/L`` (L the
  suspension-point-to-centroid distance), the sway angle ``theta_a`` of the model's
  outputs (a coordinate of rigid5 and flex7, an output row of the multibody
  linearization);
* the mode's mass sits at ``p_h − c_n u + η_n e`` (u the hanger direction, down; e the
  hopper's lateral axis, whose vertical component is ``+θ_a``), ``c_n`` above the hopper
  centroid, which is taken as the concrete's centroid (``h/2`` above the floor); its
  velocity along e is

      v_n·q̇ = hopper_a' − c_n θ_a' = (1 − c_n/L) hopper_a' + (c_n/L) suspension_a';

* kinetic energy added ``Σ m_n [(v_n·q̇) η̇_n + ½ η̇_n²]`` (the whole concrete mass stays
  in the hopper's mass), potential added ``Σ [m_n g θ_a η_n + ½ m_n ω_n² η_n²]`` (gravity
  pushes the mass down the tilted floor), damping ``2 ζ_n ω_n m_n`` on ``η_n``.

So ``M ← M + Σ m_n (v_n e_nᵀ + e_n v_nᵀ + e_n e_nᵀ)``, ``K ← K + Σ [m_n ω_n² e_n e_nᵀ +
m_n g (Θ_a e_nᵀ + e_n Θ_aᵀ)]`` (``Θ_a`` the tilt row, ``e_n`` the unit vector of ``η_n``)
and ``C ← C + Σ 2 ζ_n ω_n m_n e_n e_nᵀ``. The oscillator's equation is
``η_n'' + 2ζ_nω_nη_n' + ω_n² η_n = −(v_n·q̈ + g θ_a)``: a point pendulum swinging alone at
``ω² = g/L`` drives it with ``c_n θ''`` only (a level hopper would give ``−L θ''``, which
makes the concrete a tuned-mass damper of the sway).

The height of the mass is ``c_n + h/2 = H_n − g/ω_n² = h − (2/k_n) tanh(k_n h/2)``
(:meth:`~spreadsim.slosh.equivalent.SloshMode.mass_height`), not the moment arm ``H_n`` of
the equivalent model (:attr:`~spreadsim.slosh.equivalent.SloshMode.arm`): that arm includes
the floor pressure,
whose hydrostatic part ``m_n g η_n`` (the displaced surface) is here the tilted floor's
potential; counted in the arm as well it would be counted twice. With this height the
coupled model's loads on the hopper under translation are the equivalent model's
(``M_y = −m_c a (h/2 + W²/(12h)) − Σ m_n H_n η_n''`` about the floor centre, because
``Σ_n m_n g/ω_n² = m_c W²/(12h)`` with ``m_c = ρ W B h`` the concrete's mass),
and the linear potential flow in a pitching rectangular tank gives the same mode equation
(``docs/vibration.md``).

The same augmentation serves every model whose outputs include the hopper's
``hopper_x`` / ``hopper_y`` and the sway angles ``theta_x`` / ``theta_y``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.linear.operating import SloshCoupling
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.scenario import Scenario, ScenarioError
from spreadsim.slosh.selection import SOURCE_CALIBRATION as SELECTED_CALIBRATION
from spreadsim.slosh.selection import SOURCE_FITTED

if TYPE_CHECKING:
    from spreadsim.slosh.calibrate import CalibratedSloshModel
    from spreadsim.slosh.equivalent import EquivalentSloshModel, SloshMode

__all__ = ["with_slosh", "SLOSH_PART", "slosh_model_source", "SOURCE_THEORY", "SOURCE_CALIBRATION"]

#: ``slosh_model_source`` of a system whose slosh modes are potential theory with ``slosh.rom_damping_ratio``
SOURCE_THEORY = SOURCE_FITTED
#: ... and of one calibrated on a CFD run (frequencies and damping ratios from the fit)
SOURCE_CALIBRATION = SELECTED_CALIBRATION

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
    slosh = system.operating_point.slosh
    return {"source": slosh.source, "reason": slosh.reason} if slosh is not None else {"source": "none", "reason": None}


def _position_row(system: SecondOrderSystem, name: str) -> np.ndarray:
    """The ``Cd`` row of output ``name``, which must be a position (no velocity or acceleration terms)."""
    r = system.outputs.index(name)
    if np.any(system.Cv[r]) or np.any(system.Ca[r]):
        raise ValueError(f"with_slosh: output {name} is not a position (it has velocity or acceleration terms)")
    return np.asarray(system.Cd[r], dtype=float)


def _hopper_rows(system: SecondOrderSystem) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per horizontal axis the system has: the rows of the hopper centroid's position
    ``hopper_a`` [m] and of the hopper's tilt ``theta_a`` [rad] (the hanger's sway angle,
    ``(hopper_a − suspension_a)/L``)."""
    axes = "".join(a for a in "xy" if f"hopper_{a}" in system.outputs)
    if not axes:
        raise ValueError("with_slosh: the system has no hopper_x / hopper_y output to couple the slosh modes to")
    missing = [f"theta_{a}" for a in axes if f"theta_{a}" not in system.outputs]
    if missing:
        raise ValueError(
            f"with_slosh: the system has no {' / '.join(missing)} output: the slosh modes live in the frame of the "
            "hopper, which tilts with its hanger by (hopper - suspension point) / L"
        )
    return {a: (_position_row(system, f"hopper_{a}"), _position_row(system, f"theta_{a}")) for a in axes}


def _equivalent_model(
    scenario: Scenario, axes: str, n_modes: int, calibration: CalibratedSloshModel | str | Path | None, explicit: bool
) -> tuple[EquivalentSloshModel | None, str, str | None]:
    """The equivalent slosh model (None: the concrete moves with the hopper), its source and
    why (:func:`spreadsim.slosh.selection.select_slosh_model`, the one rule of every stage)."""
    from spreadsim.slosh.selection import select_slosh_model

    eq, info = select_slosh_model(scenario, calibration, explicit=explicit, axes=axes, n_modes=n_modes)
    return eq, info["source"], info["reason"]


def _first_modes(eq: EquivalentSloshModel, axes: str, n_modes: int) -> list[SloshMode]:
    """The first ``n_modes`` modes per axis of ``eq`` (a calibration may carry more: the
    linear model has the same slosh coordinates whatever model supplies them)."""
    return [md for a in axes for md in sorted((m for m in eq.modes if m.axis == a), key=lambda m: m.order)[:n_modes]]


def _sloshing_masses(
    system: SecondOrderSystem, scenario: Scenario, modes: list[SloshMode], axes: str
) -> dict[str, float]:
    """Sloshing mass per axis [kg]; refused when it exceeds the hopper's mass."""
    per_axis = {a: float(sum(md.mass for md in modes if md.axis == a)) for a in axes}
    sloshing = max(per_axis.values())
    recorded = system.operating_point.hopper_mass_kg
    hopper_mass = float(recorded if recorded is not None else scenario.machine.hopper.mass)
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

    mass: np.ndarray  # Σ m_n (v_n e_nᵀ + e_n v_nᵀ + e_n e_nᵀ)
    stiffness: np.ndarray  # Σ m_n ω_n² e_n e_nᵀ + m_n g (Θ e_nᵀ + e_n Θᵀ)
    damping: np.ndarray  # Σ 2 ζ_n ω_n m_n e_n e_nᵀ
    rigid_share: np.ndarray  # Σ m_n v_n v_nᵀ: the oscillators' motion with the hopper, taken from its part
    slosh_mass: np.ndarray  # Σ m_n (v_n + e_n)(v_n + e_n)ᵀ: the oscillators' kinetic energy along their axes
    #: per axis: the stiffness and the damping row of the oscillators' force on the hopper
    force_rows: dict[str, tuple[np.ndarray, np.ndarray]]
    names: list[str]  # of the new coordinates
    arms: dict[str, float]  # c_n per new coordinate [m]


def _slosh_terms(
    system: SecondOrderSystem,
    modes: list[SloshMode],
    fill_height: float,
    rows: dict[str, tuple[np.ndarray, np.ndarray]],
    g: float,
    pitch_inertia: tuple[float, float] = (0.0, 0.0),
) -> _SloshTerms:
    """Mass, stiffness and damping of every slosh oscillator in the hopper's frame:
    velocity row ``v_n = J_a − c_n Θ_a`` (``J_a`` the hopper centroid's position row,
    ``Θ_a`` its tilt, ``c_n`` the height of the mass
    (:meth:`~spreadsim.slosh.equivalent.SloshMode.mass_height`) above the concrete's
    centroid ``h/2``), spring ``m_n ω_n²``, the tilted floor's ``m_n g θ_a η_n``, damper
    ``2 ζ_n m_n ω_n``; and the concrete's own rotational inertia ``I Θ_a'²/2`` about each
    axis that sloshes (``pitch_inertia`` = (I_x, I_y) of
    :meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.pitch_inertia`; X modes turn about Y)."""
    n = system.n
    size = n + len(modes)
    zeros = [np.zeros((size, size)) for _ in range(5)]
    terms = _SloshTerms(*zeros, {a: (np.zeros(size), np.zeros(size)) for a in rows}, [], {})
    for j, md in enumerate(modes):
        i = n + j
        J, tilt = (np.concatenate([r, np.zeros(len(modes))]) for r in rows[md.axis])
        arm = md.mass_height(fill_height) - 0.5 * fill_height
        v = J - arm * tilt
        e = np.zeros(size)
        e[i] = 1.0
        omega = md.omega(g, fill_height)
        k, c = md.mass * omega**2, 2.0 * md.damping_ratio * md.mass * omega
        terms.mass += md.mass * (np.outer(v, e) + np.outer(e, v) + np.outer(e, e))
        terms.stiffness += k * np.outer(e, e) + md.mass * g * (np.outer(tilt, e) + np.outer(e, tilt))
        terms.damping += c * np.outer(e, e)
        terms.rigid_share += md.mass * np.outer(v, v)
        terms.slosh_mass += md.mass * np.outer(v + e, v + e)
        name = f"slosh_{md.axis}{md.order}"
        terms.names.append(name)
        terms.arms[name] = arm
        terms.force_rows[md.axis][0][i] = k
        terms.force_rows[md.axis][1][i] = c
    for axis in {md.axis for md in modes}:
        tilt = np.concatenate([rows[axis][1], np.zeros(len(modes))])
        inertia = pitch_inertia[1] if axis == "x" else pitch_inertia[0]
        terms.mass += inertia * np.outer(tilt, tilt)
        terms.slosh_mass += inertia * np.outer(tilt, tilt)
    return terms


def _slosh_parts(
    system: SecondOrderSystem, terms: _SloshTerms, k_new: int
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The system's energy parts padded, with the sloshing concrete as a part of its own:
    its kinetic energy ``½ m_n (v_n·q̇ + η̇_n)²`` (the oscillator's motion along its axis,
    taken from the hopper's part, which keeps the rest of the hopper's rigid motion), its
    spring and the tilted floor's gravity coupling, its damper. No mass parts when the
    system has no ``hopper`` part to take its mass from."""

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
        stiffness_parts[SLOSH_PART] = terms.stiffness
    if damping_parts:
        damping_parts[SLOSH_PART] = terms.damping
    return mass_parts, stiffness_parts, damping_parts


def _positive_definite(M: np.ndarray) -> None:
    """Refuse a mass matrix that is not positive definite (the oscillators' coupling
    outweighs the hopper's own mass)."""
    try:
        np.linalg.cholesky(0.5 * (M + M.T))
    except np.linalg.LinAlgError:
        raise ScenarioError(
            "machine.hopper.mass",
            "with the slosh modes the mass matrix is not positive definite (the sloshing concrete outweighs the "
            "hopper's motion); raise the hopper mass or lower the fill, or set vibration.slosh_modes = 0",
        ) from None


def with_slosh(
    system: SecondOrderSystem,
    scenario: Scenario,
    n_modes: int,
    calibration: CalibratedSloshModel | str | Path | None = None,
    *,
    explicit: bool = False,
) -> SecondOrderSystem:
    """``system`` with ``n_modes`` slosh modes per horizontal axis coupled to its hopper,
    in the frame of the tilting hopper (module docstring).

    Parameters
    ----------
    system
        A linear model with hopper position outputs ``hopper_x`` (and ``hopper_y``) and
        the hanger's sway angles ``theta_x`` (and ``theta_y``), the hopper's tilt.
    scenario
        Hopper geometry, fill, concrete density, gravity and ``slosh.rom_damping_ratio``.
    n_modes
        Slosh modes per axis (the antisymmetric modes 1, 3, 5, ...); 0 returns ``system``.
    calibration
        Equivalent model calibrated on a CFD run of this hopper
        (:func:`spreadsim.slosh.calibrate.calibrate`), or its ``slosh_model.json``, or None. Which
        slosh model is coupled follows the one rule of
        :func:`spreadsim.slosh.selection.select_slosh_model` (the calibration when it is of
        this hopper and concrete, else potential theory with a damping valid for this
        concrete, or no modes when the concrete moves with the hopper); which was used and
        why is in the operating point (:func:`slosh_model_source`). Only its first
        ``n_modes`` modes per axis are coupled.
    explicit
        The calibration is the user's file (``--slosh-model``): one not usable for this
        hopper and concrete is an error, never replaced.

    Returns
    -------
    SecondOrderSystem
        With coordinates ``slosh_x1``, ``slosh_x3``, ... [m] (relative to the hopper,
        along its lateral axis) and outputs ``slosh_force_x`` / ``slosh_force_y`` [N]
        (the oscillators' spring and damper force on the hopper along that axis).

    Raises
    ------
    ValueError
        If the system has no hopper position or sway-angle output.
    ScenarioError
        If the sloshing mass exceeds the hopper mass, or the mass matrix with the
        oscillators is not positive definite (``machine.hopper.mass``).
    """
    if n_modes == 0:
        return system
    rows = _hopper_rows(system)
    axes = "".join(rows)
    eq, source, reason = _equivalent_model(scenario, axes, n_modes, calibration, explicit)
    if eq is None:  # the concrete moves with the hopper: no slosh modes, and the reason recorded
        operating = dataclasses.replace(system.operating_point, slosh=SloshCoupling(0, source, reason))
        return dataclasses.replace(system, operating_point=operating)
    modes = _first_modes(eq, axes, n_modes)
    g = scenario.environment.gravity
    n, k_new = system.n, len(modes)
    per_axis = _sloshing_masses(system, scenario, modes, axes)
    terms = _slosh_terms(system, modes, eq.fill_height, rows, g, eq.pitch_inertia())
    M = _pad(system.M, k_new) + terms.mass
    _positive_definite(M)
    K, C = _pad(system.K, k_new) + terms.stiffness, _pad(system.C, k_new) + terms.damping
    units = dict(system.units) | dict.fromkeys(terms.names, "m") | {f"slosh_force_{a}": "N" for a in axes}

    def pad_rows(a: np.ndarray) -> np.ndarray:
        return np.hstack([a, np.zeros((a.shape[0], k_new))])

    mass_parts, stiffness_parts, damping_parts = _slosh_parts(system, terms, k_new)
    pad_vector = np.zeros(k_new)  # a rigid translation leaves the concrete at rest relative to the hopper
    coupling = SloshCoupling(
        n_modes,
        source,
        reason,
        sloshing_mass_kg=per_axis,
        frequencies_hz={f"{md.axis}{md.order}": md.omega(g, eq.fill_height) / (2.0 * math.pi) for md in modes},
        arms_m=dict(terms.arms),
    )
    operating = dataclasses.replace(system.operating_point, slosh=coupling)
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
