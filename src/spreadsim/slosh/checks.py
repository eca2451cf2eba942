"""The slosh stage's checks of its CFD run: the paper's Fig. 7 statements, potential
theory, volume conservation (records of :func:`spreadsim.verdicts.check`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from spreadsim.verdicts import Check, check, finite_number

if TYPE_CHECKING:
    from spreadsim.summaries import SloshSummary

__all__ = [
    "slosh_checks",
    "PAPER_PEAK_TIME_S",
    "PAPER_FLAT_TIME_S",
    "PEAK_TIME_TOLERANCE_S",
    "CFD_FREQUENCY_TOLERANCE",
    "VOLUME_TOLERANCE",
]

#: Paper §7: "when t = 0.5 s, the fluctuation of liquid level reaches its maximum value" [s].
PAPER_PEAK_TIME_S = 0.5
#: Paper §7: "when t = 2.5 s, the fluctuation of liquid level tends to flatten obviously" [s].
PAPER_FLAT_TIME_S = 2.5
#: The paper reads its peak time off the Fig. 7 snapshots (t = 0, 0.5, 1.5, ... s): it
#: cannot place the peak closer than half the spacing of its first two instants [s].
PEAK_TIME_TOLERANCE_S = 0.25
#: First sloshing frequency of the CFD against potential theory at low viscosity:
#: -0.07 % measured, 2 % asserted (tests/test_slosh_cfd.py, docs/validation.md); a
#: viscous liquid is lower by about its damping ratio more (Stokes layers shift the
#: frequency by about the decay rate, Miles 1967), added per run.
CFD_FREQUENCY_TOLERANCE = 0.02
#: Concrete volume change over the run: interFoam's MULES keeps the phase to < 1e-6 on
#: the paper case (docs/validation.md); 0.1 % marks a leaking run well below the stage's
#: failure limit ``slosh.max_volume_change`` (1 %).
VOLUME_TOLERANCE = 1e-3

_WHY_PEAK = (
    "The paper names the instant of its Fig. 7 snapshots (0, 0.5, 1.5, 2.5, 3.5, 4 s) at which the surface looks highest, "
    "so its 0.5 s stands for a peak between about 0.25 s and 1 s. A surface set moving by an initial velocity peaks about a "
    "quarter of the first sloshing period after the start, earlier at the observation section near the wall than at the wall "
    "itself; that period depends on the hopper width and fill depth, which the paper does not give: our assumed 1.6 m wide, "
    "0.6 m deep concrete (docs/scenario.md) peaks near 0.3 s, and a peak at 0.5 s fits a hopper about 2.3 m wide "
    "(docs/validation.md, 'Our numbers against the paper's')."
)
_WHY_FLAT = (
    "The paper gives no measure of 'flatten obviously'. With the paper's viscosity of 20 Pa s the CFD's first mode is damped "
    "by a ratio of about 0.05, so a wave keeps about half of its peak after 2.5 s and falls below 5 % only after ten seconds or "
    "more; a surface flat by 2.5 s would need a damping ratio near 0.3 (docs/validation.md, 'Our numbers against the paper's')."
)


def slosh_checks(summary: SloshSummary, t: np.ndarray, eta_observation: np.ndarray) -> list[Check]:
    """The checks of one CFD run.

    Parameters
    ----------
    summary
        The run's summary (``peak_time_s``, ``peak_height_m``, ``settle_time_s``,
        ``settle_time_fit_s``, ``first_mode_hz``, ``first_mode_potential_theory_hz``,
        ``first_mode_damping_ratio``, ``volume_change_max_rel``).
    t, eta_observation
        Time [s] and surface elevation above the rest level at the observation section [m].

    Returns
    -------
    list of Check
        Check records: the peak time and the flat surface against the paper's Fig. 7, the
        peak height (shown, not given by the paper), the first mode against potential
        theory, the volume change.
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(eta_observation, dtype=float))
    rows = [_peak_time_check(summary, t)]
    rows.append(_flat_surface_check(summary, t, a))
    rows.append(
        check(
            "paper",
            "peak height of the surface above the rest level",
            summary.peak_height_m,
            None,
            "paper §7, Fig. 8: drawn, no number given",
            "m",
        )
    )
    rows.append(_first_mode_check(summary))
    rows.append(
        check(
            "conservation",
            "concrete volume change over the run (largest, relative)",
            summary.volume_change_max_rel,
            0.0,
            "incompressible phases: exactly 0",
            "",
            VOLUME_TOLERANCE,
            absolute=True,
            note="0.1 %: interFoam kept the volume to < 1e-6 on the paper case (docs/validation.md)",
        )
    )
    return rows


def _peak_time_check(summary: SloshSummary, t: np.ndarray) -> Check:
    """The time of the highest surface against the paper's 0.5 s, within half the spacing
    of its snapshots; for information only where the paper's statement does not apply: a
    run loaded otherwise than by the paper's initial velocity (its peak follows the move),
    or one that ends before the paper's window of the peak (0.5 + 0.25 s) does."""
    t_end = float(t[-1]) if t.size else float("nan")
    loading = summary.loading if summary.loading is not None else "initial_velocity"
    tolerance: float | None = PEAK_TIME_TOLERANCE_S
    note = "±0.25 s: half the spacing of the paper's first two Fig. 7 snapshots (0 and 0.5 s), its time resolution"
    if loading != "initial_velocity":
        tolerance = None
        note = (
            f"not compared: the paper's peak follows its initial velocity (the relative method, paper §7); this run is "
            f"loaded by slosh.loading = {loading!r}, whose peak follows the move"
        )
    elif not t_end >= PAPER_PEAK_TIME_S + PEAK_TIME_TOLERANCE_S:
        tolerance = None
        note = (
            f"not compared: the run simulated {t_end:g} s, less than the paper's window of the peak "
            f"(up to {PAPER_PEAK_TIME_S + PEAK_TIME_TOLERANCE_S:g} s)"
        )
    return check(
        "paper",
        "time of the highest concrete surface (observation section)",
        summary.peak_time_s,
        PAPER_PEAK_TIME_S,
        "paper §7, Fig. 7: the fluctuation is largest at t = 0.5 s",
        "s",
        tolerance,
        absolute=True,
        note=note,
        explanation=_WHY_PEAK,
    )


def _flat_surface_check(summary: SloshSummary, t: np.ndarray, a: np.ndarray) -> Check:
    """The largest elevation ``a`` (absolute, at times ``t``) after the paper's 2.5 s
    relative to its peak, with a note on when the surface settled (or not: the run ended
    first)."""
    t_end = float(t[-1]) if t.size else float("nan")
    ratio = None
    if t.size and t_end >= PAPER_FLAT_TIME_S and a.max() > 0:
        ratio = float(a[t >= PAPER_FLAT_TIME_S].max() / a.max())
    settle, settle_fit = finite_number(summary.settle_time_s), finite_number(summary.settle_time_fit_s)
    if ratio is None:
        note = f"not reached: the run simulated {t_end:g} s"
    elif settle is not None:
        note = f"below 5 % of the peak from t = {settle:.3g} s on"
    else:
        note = f"still above 5 % of the peak at the end of the {t_end:g} s run" + (
            f"; the fitted decay reaches 5 % at t ≈ {settle_fit:.3g} s" if settle_fit is not None else ""
        )
    return check(
        "paper",
        "largest surface elevation after 2.5 s relative to its peak",
        ratio,
        None,
        "paper §7, Fig. 7: 'tends to flatten obviously' by t = 2.5 s (no number)",
        "",
        None,
        note=note,
        explanation=_WHY_FLAT,
    )


def _first_mode_check(summary: SloshSummary) -> Check:
    """The CFD's first sloshing frequency against potential theory, within 2 % plus the
    run's damping ratio (a viscous liquid sloshes lower)."""
    zeta = finite_number(summary.first_mode_damping_ratio)
    tol = CFD_FREQUENCY_TOLERANCE + (zeta or 0.0)
    return check(
        "analytic",
        "first sloshing frequency against inviscid potential theory",
        summary.first_mode_hz,
        summary.first_mode_potential_theory_hz,
        "f = √(g k tanh(k h))/(2π), k = π/W (linear potential theory)",
        "Hz",
        tol,
        note=(
            f"±{100 * tol:.1f} %: 2 % (the CFD at low viscosity, docs/validation.md) plus the damping ratio "
            f"{zeta:.3f} of the viscous concrete, which lowers the frequency by about as much"
            if zeta is not None
            else "the run holds too few periods to fit the first mode"
        ),
    )
