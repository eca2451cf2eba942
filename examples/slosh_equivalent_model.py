"""Slosh of the paper move with the equivalent spring-mass model, in 10 ms macro-steps.

A hopper fixed to the trolley makes the paper scenario's 4 m move twice: (1) following
the ideal trapezoidal profile of ``drive.x`` and (2) with the trolley acceleration of the
rigid5 simulation (servo drive, with the reaction of the swinging load). The equivalent
model (potential-theory modes, damping fitted to the paper-case CFD) is advanced by the
same ``init / step / outputs`` loop a co-simulation master runs; the example prints the
peak wall elevation and slosh force of both. (For the hopper *hung* as the models' point
mass, the body force at its mass point is purely axial at every instant -- the rod
carries no lateral force -- so the translation-only model sees no lateral excitation at
all: its slosh comes from the frame's rotation, which ``slosh.loading = "simulation"``
gives the CFD.)

Run: ``python examples/slosh_equivalent_model.py``
"""

from __future__ import annotations

import numpy as np

from spreadsim.lagrange.simulation import simulate
from spreadsim.scenario import load_scenario
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.slosh.loading import trapezoid_acceleration


def drive(model: EquivalentSloshModel, t: np.ndarray, ax: np.ndarray, az: np.ndarray) -> dict[str, float]:
    """Advance ``model`` through the acceleration samples; peak |eta| at the walls and |F_x - F_inertia|."""
    model.init(0.0, (ax[0], 0.0, az[0]), macro_step=float(t[1] - t[0]))
    eta, slosh_force = 0.0, 0.0
    for k in range(1, t.size):
        a = (float(ax[k - 1]), 0.0, float(az[k - 1]))  # held over the macro-step
        model.step(float(t[k]), a)
        out = model.outputs()
        eta = max(eta, abs(out["eta_left_wall"]))
        slosh_force = max(slosh_force, abs(out["force"][0] + model.mass * a[0]))  # minus the rigid inertia
    return {"eta": eta, "force": slosh_force}


def main() -> None:
    s = load_scenario(None)
    dx = s.drive.x
    t = np.arange(0.0, 14.0 + 1e-9, 0.01)
    tab = trapezoid_acceleration(dx.distance, dx.v_max, dx.a_max, dx.start_time, t[-1])
    rigid = drive(EquivalentSloshModel.from_scenario(s, axes="x"), t, np.interp(t, tab[:, 0], tab[:, 1]), 0 * t)

    ds = simulate("rigid5", s).dataset
    ts = ds["t"].values
    a_trolley = np.gradient(ds["x_dot"].values, ts)
    servo = drive(EquivalentSloshModel.from_scenario(s, axes="x"), t, np.interp(t, ts, a_trolley), 0 * t)

    m = EquivalentSloshModel.from_scenario(s, axes="x")
    print(
        f"equivalent model: {len(m.modes)} X modes, f1 = {m.modes[0].omega(s.environment.gravity, m.fill_height) / (2 * np.pi):.3f} Hz, "
        f"m1 = {m.modes[0].mass:.0f} kg of {m.mass:.0f} kg, zeta = {m.modes[0].damping_ratio:.3f}"
    )
    print(
        f"rigid hopper on the ideal trapezoid: peak wall elevation {1000 * rigid['eta']:.1f} mm, "
        f"peak slosh force {rigid['force'] / 1000:.2f} kN"
    )
    print(
        f"trolley acceleration of the rigid5 run: peak wall elevation {1000 * servo['eta']:.1f} mm, "
        f"peak slosh force {servo['force'] / 1000:.2f} kN"
    )
    print(f"servo/ideal elevation ratio: {servo['eta'] / rigid['eta']:.2f}")


if __name__ == "__main__":
    main()
