"""flex7: static beam deflection under the parked trolley along the span.

Run: python examples/beam_deflection_along_span.py

Parks the trolley at several positions (released from undeflected beams, heavily
damped) and compares the settled trolley deflection with the weight share over the
point stiffness of one simply supported beam, (M + m) g / 2 / k(x) with
k(x) = 3 E I r / (x^2 (r - x)^2) (paper eq. 16).
"""

from __future__ import annotations

from spreadsim import load_scenario
from spreadsim.lagrange.simulation import simulate
from spreadsim.section import section_properties


def main() -> None:
    worst = 0.0
    for x in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0):
        sc = load_scenario(
            None,
            [
                "drive.x.mode=free",
                "machine.damping.x=1e9",
                f"initial.x={x}",
                "initial.settle=false",
                "machine.beams.damping_ratio=0.3",
                "machine.damping.l=2e5",
                "simulation.t_end=4.0",
            ],
        )
        z = simulate("flex7", sc).dataset["z"].values[-1]
        r, E, I = sc.machine.beams.span, sc.machine.beams.material.E, section_properties(sc.machine.beams.section).I_yy
        k = 3 * E * I * r / (x**2 * (r - x) ** 2)
        expected = -(sc.machine.trolley.mass + sc.machine.hopper.mass) * sc.environment.gravity / (2 * k)
        err = abs(z / expected - 1)
        worst = max(worst, err)
        print(f"x = {x:.1f} m: deflection {z * 1e3:8.4f} mm, (M+m)g/(2k) = {expected * 1e3:8.4f} mm")
    print(f"largest relative difference: {worst:.2e}")


if __name__ == "__main__":
    main()
