"""How stiff must the trolley drive be? Sway mode of the parked hopper vs servo bandwidth.

Run: python examples/sway_vs_servo_bandwidth.py

Linearizes rigid5 at mid-span with the trolley held by its velocity drive's position
loop (spring (M+m) w^2, damper 2 (M+m) w, w = 2 pi bandwidth) and prints the X-sway
frequency and damping ratio. A soft loop lets the trolley move with the load (free
trolley, f = sqrt(g (M+m) / (M l)) / 2 pi); a stiff loop holds it (f = sqrt(g/l) / 2 pi);
in between the servo damps the sway most.
"""

from __future__ import annotations

import math

from spreadsim import load_scenario
from spreadsim.lagrange.linearize import linearize
from spreadsim.linear.modes import damped_modes


def main() -> None:
    g, M, m, l = 9.80665, 2000.0, 7000.0, 1.2
    print(
        f"free trolley {math.sqrt(g * (M + m) / (M * l)) / (2 * math.pi):.4f} Hz, held trolley {math.sqrt(g / l) / (2 * math.pi):.4f} Hz"
    )
    print("bandwidth [Hz]  sway X [Hz]  damping ratio [-]  (mode label)")
    for bandwidth in (0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 20.0):
        sc = load_scenario(None, [f"drive.x.bandwidth={bandwidth}", "machine.damping.x=0.0"])
        system = linearize("rigid5", sc, drive_condition="servo")
        modes = damped_modes(system)
        # the oscillatory mode in which the X sway angle holds the largest energy share
        i = system.coordinates.index("theta_x")
        weight = (
            abs(modes.shapes[i]) ** 2
            * system.M[i, i]
            / (abs(modes.shapes) ** 2 * system.M.diagonal()[:, None]).sum(axis=0)
        )
        k = max(modes.oscillatory, key=lambda j: weight[j])
        print(
            f"{bandwidth:14.2f}  {modes.frequencies_hz[k]:11.4f}  {modes.damping_ratios[k]:17.4f}  ({modes.labels[k]})"
        )


if __name__ == "__main__":
    main()
