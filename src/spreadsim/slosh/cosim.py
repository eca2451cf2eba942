"""The slosh CFD as a co-simulation subsystem: ``init / step / outputs`` in macro-steps.

A co-simulation master owns the loop: it calls :meth:`SloshSubsystem.init`, then
repeatedly :meth:`SloshSubsystem.step` with the hopper acceleration it computed for the
next macro-step, and reads :meth:`SloshSubsystem.outputs` (the loads of the concrete on
the hopper) to feed its multibody model -- two-way coupling, where the paper's chain is
one-way. Each step restarts interFoam from its last written time with the acceleration
table extended (held constant over the macro-step); the time step carries over, so a
restart costs about the solver start-up (~0.3 s).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .case import SloshCase, write_case
from .read import field_times, read_forces, read_table
from .run import run_solver, run_utility

__all__ = ["SloshSubsystem"]

_EPS = 1e-6


class SloshSubsystem:
    """interFoam run advanced by a master in macro-steps.

    Parameters
    ----------
    case
        The case; its loading is replaced by the accelerations given to :meth:`step`
        (``initial_velocity`` is kept, so the paper's start can be combined with it).
    workdir
        New or empty directory for the OpenFOAM case.
    depth
        Hopper depth along Y [m]; outputs are for the whole hopper.
    """

    def __init__(self, case: SloshCase, workdir: str | Path, depth: float = 1.0) -> None:
        self.case = case
        self.root = Path(workdir)
        self.depth = depth
        self.t = 0.0
        self._table: list[tuple[float, float, float]] = []
        self._last: dict[str, Any] = {}

    # ------------------------------------------------------------------ protocol
    def init(self, t0: float = 0.0, acceleration: tuple[float, float] = (0.0, 0.0), macro_step: float = 0.05) -> None:
        """Write and initialize the case at time ``t0`` [s] with hopper acceleration ``(a_x, a_z)``."""
        if t0 != 0.0:
            raise ValueError("the CFD subsystem starts at t0 = 0")
        ax, az = acceleration
        self._table = [(0.0, ax, az), (1e9, ax, az)]
        case = replace(self.case, acceleration=tuple(self._table), t_end=macro_step,
                       write_interval=macro_step, sample_interval=min(self.case.sample_interval, macro_step))
        write_case(case, self.root)
        run_utility(self.root, "blockMesh")
        if case.uses_set_fields:
            run_utility(self.root, "setFields")
        self.t = 0.0
        self._macro = macro_step

    def step(self, t_next: float, acceleration: tuple[float, float]) -> None:
        """Advance to ``t_next`` [s] with the hopper acceleration ``(a_x, a_z)`` [m/s^2] held constant."""
        from foamlib import FoamFile

        if t_next <= self.t + _EPS:
            raise ValueError(f"t_next = {t_next:g} must exceed the current time {self.t:g}")
        ax, az = acceleration
        table = [row for row in self._table if row[0] <= self.t + _EPS / 2]
        table += [(self.t + _EPS, ax, az), (t_next + 1e9, ax, az)]
        self._table = table
        rows = "\n".join(f"({t:.12g} (({a:.9g} 0 {b:.9g}) (0 0 0) (0 0 0)))" for t, a, b in table)
        (self.root / "constant" / "acceleration.dat").write_text(f"(\n{rows}\n)\n")
        control = FoamFile(self.root / "system" / "controlDict")
        control["endTime"] = float(t_next)
        control["writeInterval"] = float(t_next - self.t)
        times = field_times(self.root)
        if times and times[-1] != "0":
            uniform = self.root / times[-1] / "uniform" / "time"
            if uniform.is_file():
                control["deltaT"] = float(FoamFile(uniform)["deltaT"])  # carry the time step over
        run_solver(self.root, "interFoam", n_procs=1, t_end=t_next)
        t_prev, self.t = self.t, t_next
        self._last = self._loads(t_prev, t_next)

    def outputs(self) -> dict[str, float]:
        """Loads of the concrete on the hopper over the last macro-step (whole hopper).

        ``F_x, F_z, M_y`` at the end of the step and their means over the step
        (``*_mean``: the impulse divided by the step, what a master should apply to
        conserve momentum) [N, N m]; surface elevations at both walls [m].
        """
        return dict(self._last)

    # ------------------------------------------------------------------ helpers
    def _loads(self, t0: float, t1: float) -> dict[str, float]:
        thick = self.case.mesh.thickness
        f = read_forces(self.root, "forces")
        t = f["t"]
        sel = (t > t0) & (t <= t1 + 1e-12)
        scale = self.depth / thick
        fx, fz, my = f["force"][:, 0] * scale, f["force"][:, 2] * scale, f["moment"][:, 1] * scale
        out: dict[str, float] = {"t": t1}
        for name, v in (("F_x", fx), ("F_z", fz), ("M_y", my)):
            out[name] = float(v[sel][-1]) if sel.any() else float("nan")
            if sel.sum() > 1:
                tt = np.concatenate([[t0], t[sel]])
                vv = np.concatenate([[v[sel][0]], v[sel]])
                out[f"{name}_mean"] = float(np.trapezoid(vv, tt) / (t1 - t0))
            else:
                out[f"{name}_mean"] = out[name]
        probes = read_table(self.root, "surfaceProbes", "alpha.concrete")
        m = self.case.mesh
        nz = m.cells_z
        last = probes[-1, 1:]
        cols = list(self.case.sample_columns())
        for j, name in enumerate(cols):
            if name in ("left_wall", "right_wall"):
                out[f"eta_{name}"] = float(last[j * nz:(j + 1) * nz] @ m.dz - self.case.section.fill_height)
        return out
