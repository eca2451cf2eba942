"""Hopper sway after a trolley move: measured vs analytic pendulum frequency.

Run: python examples/sway_frequencies.py

Simulates the paper's spreader with rigid5 (trolley driven, then held by its servo)
and with the trolley free to roll, and compares the sway frequency seen in the
simulation with the small-oscillation formulas omega^2 = g/l (held trolley) and
omega^2 = g (M + m) / (M l) (free trolley).
"""

from __future__ import annotations

import math

import numpy as np

from spreadsim import load_scenario
from spreadsim.lagrange.simulation import simulate


def zero_crossing_frequency(t: np.ndarray, signal: np.ndarray) -> float:
    s = signal - signal.mean()
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    tc = t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])
    return (len(tc) - 1) / (tc[-1] - tc[0])


def main() -> None:
    g, M, m, l = 9.80665, 2000.0, 7000.0, 1.2
    free = load_scenario(
        None,
        [
            "drive.x.mode=free",
            "machine.damping.x=0.0",
            "initial.theta_x=0.01",
            "initial.x=4.0",
            "simulation.t_end=30.0",
            "simulation.output_dt=0.002",
        ],
    )
    held = load_scenario(
        None,
        [
            "machine.trolley.mass=1e9",
            "drive.x.mode=free",
            "initial.theta_x=0.01",
            "initial.x=4.0",
            "simulation.t_end=30.0",
            "simulation.output_dt=0.002",
        ],
    )
    for label, scenario, expected in (
        ("free trolley", free, math.sqrt(g * (M + m) / (M * l)) / (2 * math.pi)),
        ("held trolley", held, math.sqrt(g / l) / (2 * math.pi)),
    ):
        ds = simulate("rigid5", scenario).dataset
        f = zero_crossing_frequency(ds["t"].values, ds["theta_x"].values)
        print(f"{label}: simulated {f:.5f} Hz, analytic {expected:.5f} Hz, error {100 * (f / expected - 1):+.3f} %")
    move = simulate("rigid5", load_scenario())
    print(f"paper move: residual sway {move.summary.residual_sway_amplitude_m * 1e3:.1f} mm after the 4 m move")


if __name__ == "__main__":
    main()
