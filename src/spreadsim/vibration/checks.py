"""The vibration stage's checks of each model's analysis: the sway mode against the
pendulum, the effective masses against the masses that move, the linear PSD against a
simulated random response (records of :func:`spreadsim.verdicts.check`)."""

from __future__ import annotations

import math

from spreadsim.linear.operating import OperatingPoint
from spreadsim.scenario import Scenario
from spreadsim.section import beam_steel_mass
from spreadsim.summaries import VibrationSummary
from spreadsim.verdicts import Check, check, finite_number

__all__ = ["vibration_checks", "moving_mass_x", "PSD_OUTSIDE_LIMIT"]

#: Largest share of Welch bins outside the 99 % chi-square band of the linear PSD that
#: passes: 1 % is expected, 5 % is the test's limit (tests/test_vibration_frf.py, docs/validation.md).
PSD_OUTSIDE_LIMIT = 0.05


def moving_mass_x(model: str, scenario: Scenario) -> tuple[float, str]:
    """The mass [kg] a rigid X translation of ``model`` moves, from the scenario's parts,
    and its parts in words.

    rigid5 and flex7: trolley and hopper (``M + m``). The multibody model also carries the
    two cart beams (steel, section area × span), the cart body, the trolley wheels' spin
    (``½ m_w r² / r²`` each of four, :func:`~spreadsim.section.trolley_wheel_mass`)
    and, with a servo-held trolley, its drive line reflected to the rack
    (``(J_motor i² + J_pinion) / r_p²``), which turn with the travel.
    """
    mach = scenario.machine
    M, m = mach.trolley.mass, mach.hopper.mass
    if model != "multibody":
        return M + m, f"trolley M {M:g} + hopper m {m:g} kg"
    from spreadsim.section import trolley_wheel_mass

    mb, vib = scenario.multibody, scenario.vibration
    beams = 2.0 * beam_steel_mass(mach.beams)
    spin = 2.0 * trolley_wheel_mass(scenario)
    condition = vib.drive_condition
    if condition == "scenario":
        condition = "servo" if scenario.drive.x.mode == "velocity" else "free"
    drive = (
        (mb.motor_inertia * mb.gear_ratio**2 + mb.pinion_inertia) / mb.pinion_radius**2 if condition == "servo" else 0.0
    )
    total = M + m + beams + mach.cart.mass + spin + drive
    return total, (
        f"trolley M {M:g} + hopper m {m:g} + two cart beams {beams:.6g} + cart {mach.cart.mass:g} + trolley wheel spin "
        f"{spin:.4g} + trolley drive line {drive:.4g} kg"
    )


def _sway_reference(scenario: Scenario, operating_point: OperatingPoint | None) -> tuple[float, str]:
    """The held pendulum's frequency [Hz] and its source: sqrt(g/l)/2π with rigid concrete,
    with slosh modes the hand model of the hopper in its own frame
    (:func:`spreadsim.slosh.pendulum.hopper_pendulum`) with the X modes the analysis coupled
    (their frequencies as the operating point records them)."""
    from spreadsim.slosh.equivalent import EquivalentSloshModel
    from spreadsim.slosh.pendulum import hopper_pendulum

    g, length = scenario.environment.gravity, scenario.machine.hopper.length
    slosh = operating_point.slosh if operating_point is not None else None
    n = slosh.modes_per_axis if slosh is not None else 0
    if n == 0:
        return math.sqrt(g / length) / (2 * math.pi), "pendulum on a held trolley, f = √(g/l)/(2π)"
    recorded = [slosh.frequencies_hz.get(f"x{2 * j + 1}") for j in range(n)]
    eq = EquivalentSloshModel.from_scenario(scenario, n_modes=n, axes="x")
    eq = EquivalentSloshModel(
        eq.width, eq.depth, eq.fill_height, eq.density, eq.gravity, n_modes=n, axes="x",
        frequencies_hz=[finite_number(f) for f in recorded],
    )  # fmt: skip
    hand = hopper_pendulum(scenario.machine.hopper.mass, length, g, eq, "x")
    return hand.coupled_hz, (
        f"pendulum on a held trolley with the concrete's {n} X slosh mode(s) and its own rotational inertia in the "
        "hopper frame (hand model, docs/multibody.md)"
    )


def vibration_checks(model: str, scenario: Scenario, summary: VibrationSummary) -> list[Check]:
    """The checks of one model's vibration analysis.

    Parameters
    ----------
    model
        ``rigid5``, ``flex7`` or ``multibody``.
    scenario
        The scenario analysed.
    summary
        The model's summary (``mode_labels``, ``frequencies_hz``, ``effective_mass_total_kg``,
        ``random_response_check``).

    Returns
    -------
    list of Check
        Check records.
    """
    rows = []
    sway = next(
        (
            finite_number(f)
            for f, lab in zip(summary.frequencies_hz or [], summary.mode_labels or [])
            if lab == "sway X"
        ),
        None,
    )
    if sway is not None:
        reference, source = _sway_reference(scenario, summary.operating_point)
        rows.append(
            check(
                "analytic",
                f"vibration {model}: sway X mode against the pendulum",
                sway,
                reference,
                source,
                "Hz",
                0.03,
                note="3 %: the servo-held trolley gives a little, so the mode is slightly slower than a pendulum on a "
                "fixed point",
            )
        )
    total = finite_number((summary.effective_mass_total_kg or {}).get("X"))
    if total is not None:
        mass, parts = moving_mass_x(model, scenario)
        rows.append(
            check(
                "conservation",
                f"vibration {model}: effective masses in X summed over all modes",
                total,
                mass,
                f"the mass a rigid X translation moves: {parts}",
                "kg",
                1e-6,
                note="the effective masses of all modes sum to ιᵀMι, the mass that moves with a rigid translation: round-off only",
            )
        )
    rr = summary.random_response_check or {}
    if rr.get("performed"):
        rows.append(
            check(
                "cross-check",
                f"vibration {model}: simulated random response against the linear PSD (share of Welch bins outside "
                "the 99 % band)",
                rr.get("fraction_outside_99pct_band"),
                0.01,
                f"|H|² S_u of the linear model; {rr.get('bins_compared')} bins, {finite_number(rr.get('dof')) or 0:.0f} degrees of freedom "
                "each (χ² band): 1 % expected outside",
                "",
                PSD_OUTSIDE_LIMIT - 0.01,
                absolute=True,
                note=f"up to {100 * PSD_OUTSIDE_LIMIT:g} % outside passes (tests/test_vibration_frf.py); the nonlinear model "
                f"simulated for {finite_number(rr.get('duration_s')) or 0:g} s",
            )
        )
    return rows
