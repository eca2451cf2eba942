"""The slosh CFD as a co-simulation subsystem: ``init / step / outputs`` in macro-steps.

Interface (shared with :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel`, the
cheap spring-mass model for the same slot)::

    sub.init(t0, acceleration, macro_step)   # t0 [s], acceleration (a_x, a_y, a_z) [m/s^2]
    sub.step(t_next, acceleration, angular_acceleration=None)   # advance to t_next, inputs held
    out = sub.outputs()                      # loads over the step just taken
    sub.rollback()                           # undo the last step (iterating masters)

``acceleration`` is the hopper's acceleration relative to the ground (gravity not
included), in hopper axes: X the trolley travel (across the 2D CFD section), Y the cart
travel (along the hopper depth), Z up. For a tilted hopper frame pass
``g0 - R^T (g0 - a)`` (gravity's tilt included, g0 = (0, 0, -g); see
:func:`~spreadsim.slosh.loading.swaying_hopper_frame`), the acceleration at the concrete's
centroid. ``angular_acceleration`` is the hopper's ``(alpha_x, alpha_y, alpha_z)`` [rad/s^2]
in its own axes (a hopper tilting on its hanger); the CFD integrates its rate about Y and
takes the rotation (Euler, centrifugal and Coriolis terms) in interFoam's rotating frame,
the acceleration moved from the centroid to the mesh origin. ``outputs()`` returns a dict:

``t``
    time of the outputs [s];
``force``, ``moment``
    load of the concrete ON the hopper at ``t``, numpy arrays ``(X, Y, Z)`` [N] and
    ``(M_x, M_y, M_z)`` [N m] about the moment reference point (default the floor
    centre), whole hopper, the weight included;
``force_mean``, ``moment_mean``
    the averages over the macro-step (impulse / step): what an explicit master should
    apply over the next step, because they conserve momentum where the end values of a
    sloshing load do not;
``force_static``, ``moment_static``
    the loads of the concrete at rest (subtract them when the hopper mass in the
    multibody model already holds the concrete);
``sloshing_moment_mean``
    the step average of the concrete's moment about its centroid beyond its rest value
    (hopper axes) [N m]: M_y from the CFD, M_x from the Y modes -- what a master carries
    through the hanger as a couple;
``eta_left_wall``, ``eta_right_wall``
    surface elevation above the rest level at the X walls [m].

A master owns the loop: ``init``, then per macro-step the hopper acceleration it
computed goes in through ``step`` and ``outputs()["force_mean"]``, ``["moment_mean"]``
come back -- two-way coupling, where the paper's chain is one-way.

The CFD is a 2D XZ section: ``a_x`` and ``a_z`` drive interFoam (tabulated body force
``-a`` in the hopper frame); the section cannot slosh along Y, so ``F_y`` and ``M_x``
come from the Y modes of the equivalent mechanical model (potential theory, the
scenario's fitted damping). ``M_z = 0``. Each step restarts interFoam from its last
written time with the acceleration table extended; the time step carries over, so a
restart costs about the solver start-up.
"""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .case import SloshCase
from .equivalent import EquivalentSloshModel
from .foam import write_case
from .loading import TABLE_SPACING, write_acceleration_table
from .read import field_times, read_forces, read_table
from .run import check_openfoam, run_solver
from .solve import make_mesh

__all__ = ["SloshSubsystem"]

_EPS = 1e-6


class SloshSubsystem:
    """interFoam run advanced by a master in macro-steps (see the module docstring).

    Parameters
    ----------
    case
        The case; its acceleration table is replaced by the accelerations given to
        :meth:`step` (``initial_velocity`` is kept, so the paper's start can be combined
        with it). Run serially (``n_procs`` is ignored: restarts dominate).
    workdir
        New or empty directory for the OpenFOAM case.
    depth
        Hopper depth along Y [m]; outputs are for the whole hopper.
    y_model
        Model of the sloshing along Y; ``None``: the Y modes of an
        :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` of the case's
        rectangular section (3 modes, ``y_damping_ratio``).
    y_damping_ratio
        Damping ratio of the default Y model [-].
    """

    def __init__(
        self,
        case: SloshCase,
        workdir: str | Path,
        depth: float = 1.0,
        y_model: EquivalentSloshModel | None = None,
        y_damping_ratio: float = 0.05,
    ) -> None:
        if case.mesh.is_3d:
            raise ValueError(
                "the co-simulation subsystem runs the 2D section (Y from the equivalent model), not the 3D box"
            )
        self.case = case
        self.root = Path(workdir)
        self.depth = float(depth)
        sec = case.section
        xr, zr = case.reference_point
        self.reference_point = (xr, 0.5 * self.depth, zr)
        zz = np.linspace(0.0, sec.fill_height, 2001)
        xl, xrr = sec.x_bounds(zz)
        width = xrr - xl
        #: height of the concrete's centroid above the floor [m] (the point whose acceleration is given)
        self._centroid_height = float(np.trapezoid(width * zz, zz) / np.trapezoid(width, zz))
        if y_model is None:
            h = sec.area_below(sec.fill_height) / sec.width
            y_model = EquivalentSloshModel(
                sec.width,
                self.depth,
                h,
                case.rheology.density,
                case.gravity,
                n_modes=3,
                damping_ratio=y_damping_ratio,
                reference_point=self.reference_point,
                axes="y",
            )
        self.y_model = y_model
        self.t = 0.0
        self._segments: list[tuple[float, ...]] = []  # (t0, t1, a_x, a_z at the mesh origin, omega_y at t0, alpha_y)
        self._omega_y = 0.0  # rate of the hopper frame about its Y axis [rad/s]
        self._last: dict[str, Any] = {}
        self._saved: tuple[float, list[tuple[float, ...]], dict[str, Any], float] | None = None
        self._static: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ protocol
    def init(
        self,
        t0: float = 0.0,
        acceleration: Any = (0.0, 0.0, 0.0),
        macro_step: float = 0.05,
        angular_velocity: Any = (0.0, 0.0, 0.0),
    ) -> None:
        """Write, mesh and initialize the case at ``t0 = 0`` with the hopper acceleration at t0.

        ``macro_step`` [s] sets the probe interval (at most the case's); ``angular_velocity``
        the hopper frame's rate at t0 (hopper axes [rad/s]; the concrete starts at rest in it).
        """
        if t0 != 0.0:
            raise ValueError("the CFD subsystem starts at t0 = 0")
        acc = _vector(acceleration)
        check_openfoam()
        self._segments = []
        self._omega_y = float(_vector(angular_velocity)[1])
        case = replace(
            self.case,
            acceleration=((0.0, acc[0], acc[2]), (1e9, acc[0], acc[2])),
            rotation=(),
            t_end=macro_step,
            write_interval=macro_step,
            sample_interval=min(self.case.sample_interval, macro_step),
            n_procs=1,
        )
        write_case(case, self.root)
        make_mesh(case, self.root)
        self.t = 0.0
        self.y_model.init(0.0, acc)
        sec = self.case.section
        weight = -self.case.rheology.density * self.case.gravity * sec.area_below(sec.fill_height) * self.depth
        f_static = np.array([0.0, 0.0, weight])
        r = np.array([0.5 * sec.width, 0.5 * self.depth, 0.0]) - np.array(self.reference_point)
        self._static = (f_static, np.cross(r, f_static))
        self._last = {
            "t": 0.0,
            "force": f_static.copy(),
            "moment": self._static[1].copy(),
            "force_mean": f_static.copy(),
            "moment_mean": self._static[1].copy(),
            "force_static": f_static.copy(),
            "moment_static": self._static[1].copy(),
            "sloshing_moment_mean": np.zeros(3),
            "eta_left_wall": 0.0,
            "eta_right_wall": 0.0,
        }
        self._saved = None

    def step(self, t_next: float, acceleration: Any, angular_acceleration: Any = None) -> None:
        """Advance to ``t_next`` [s] with the hopper acceleration ``(a_x, a_y, a_z)`` [m/s^2]
        at the concrete's centroid and its angular acceleration (hopper axes, [rad/s^2];
        None: none) held."""
        from foamlib import FoamFile

        if not self._last:
            raise RuntimeError("call init() first")
        if t_next <= self.t + _EPS:
            raise ValueError(f"t_next = {t_next:g} must exceed the current time {self.t:g}")
        acc = _vector(acceleration)
        alpha = np.zeros(3) if angular_acceleration is None else _vector(angular_acceleration)
        self._saved = (self.t, list(self._segments), dict(self._last), self._omega_y)
        h = float(t_next) - self.t
        w_mid = self._omega_y + 0.5 * alpha[1] * h
        # the mesh origin O (left floor corner) from the centroid P: a_O = a_P + alpha x r - w^2 r, r = O - P
        rx, rz = -0.5 * self.case.section.width, -self._centroid_height
        a_ox = acc[0] + alpha[1] * rz - w_mid**2 * rx
        a_oz = acc[2] - alpha[1] * rx - w_mid**2 * rz
        self._segments.append((self.t, float(t_next), float(a_ox), float(a_oz), self._omega_y, float(alpha[1])))
        self._write_table()
        control = FoamFile(self.root / "system" / "controlDict")
        control["endTime"] = float(t_next)
        control["writeInterval"] = float(t_next - self.t)
        times = field_times(self.root)
        if times and times[-1] != "0":
            uniform = self.root / times[-1] / "uniform" / "time"
            if uniform.is_file():
                control["deltaT"] = float(FoamFile(uniform)["deltaT"])  # carry the time step over
        run_solver(self.root, "interFoam", n_procs=1, t_end=t_next)
        t_prev, self.t = self.t, float(t_next)
        self._omega_y += float(alpha[1]) * h
        self.y_model.step(t_next, acc, alpha)
        self._last = self._loads(t_prev, self.t)

    def rollback(self) -> None:
        """Undo the last :meth:`step`: delete its time folders and function-object output."""
        if self._saved is None:
            raise RuntimeError("nothing to roll back: no step since init or the last rollback")
        t_prev = self._saved[0]
        for name in field_times(self.root):
            if float(name) > t_prev + _EPS / 2:
                shutil.rmtree(self.root / name)
        post = self.root / "postProcessing"
        for fo in post.iterdir() if post.is_dir() else ():
            for d in fo.iterdir():
                try:
                    start = float(d.name)
                except ValueError:
                    continue
                if start >= t_prev - _EPS / 2:
                    shutil.rmtree(d)
        self.t, self._segments, self._last, self._omega_y = self._saved
        self._write_table()
        self.y_model.rollback()
        self._saved = None

    def outputs(self) -> dict[str, Any]:
        """Loads of the concrete on the hopper over the last macro-step (keys: module docstring)."""
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._last.items()}

    # ------------------------------------------------------------------ helpers
    def _write_table(self) -> None:
        first = self._segments[0] if self._segments else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        rows = [(0.0, first[2], first[3])]
        rot = [(0.0, first[4], first[5])]
        for t0, t1, ax, az, w0, dw in self._segments:
            # the input changes over one table spacing at the step start (interFoam splines the table)
            start = t0 + TABLE_SPACING if t0 > 0 else 0.0
            rows += [(start, ax, az), (t1, ax, az)]
            rot += [(start, w0 + dw * (start - t0), dw), (t1, w0 + dw * (t1 - t0), dw)]
        clean, clean_rot = [rows[0]], [rot[0]]
        for r, q in zip(rows[1:], rot[1:]):
            if r[0] > clean[-1][0]:
                clean.append(r)
                clean_rot.append(q)
        t_end = self._segments[-1][1] if self._segments else 0.0
        write_acceleration_table(
            self.root / "constant" / "acceleration.dat", clean, clean_rot, t_end + 10 * TABLE_SPACING
        )

    def _loads(self, t0: float, t1: float) -> dict[str, Any]:
        thick = self.case.mesh.thickness
        f = read_forces(self.root, "forces")
        t = f["t"]
        sel = (t > t0) & (t <= t1 + 1e-12)
        if not sel.any():
            raise RuntimeError(f"interFoam wrote no forces between {t0:g} and {t1:g} s")
        scale = self.depth / thick
        fx, fz, my = f["force"][:, 0] * scale, f["force"][:, 2] * scale, f["moment"][:, 1] * scale
        # the CFD moment is about (x_r, z_r) of the section; the Y reference is mid-depth
        yo = self.y_model.outputs()
        end = {}
        mean = {}
        # implicit Euler: the force written at t_k acts over (t_{k-1}, t_k] (exact discrete impulse)
        dt = np.diff(np.concatenate([[t0], t[sel]]))
        for name, v in (("F_x", fx), ("F_z", fz), ("M_y", my)):
            end[name] = float(v[sel][-1])
            mean[name] = float(np.sum(v[sel] * dt) / (t1 - t0))
        # M_y about the centroid P: M_P = M_ref + (ref - P) x F, (ref - P) = (dx, dz) in the section
        dx = self.reference_point[0] - 0.5 * self.case.section.width
        dz = self.reference_point[2] - self._centroid_height
        m_p = mean["M_y"] + dz * mean["F_x"] - dx * mean["F_z"]
        static_p = self._static[1][1] + dz * self._static[0][0] - dx * self._static[0][2] if self._static else 0.0
        out: dict[str, Any] = {
            "t": t1,
            "sloshing_moment_mean": np.array([yo["sloshing_moment_mean"][0], m_p - static_p, 0.0]),
            "force": np.array([end["F_x"], yo["force"][1], end["F_z"]]),
            "moment": np.array([yo["moment"][0], end["M_y"], 0.0]),
            "force_mean": np.array([mean["F_x"], yo["force_mean"][1], mean["F_z"]]),
            "moment_mean": np.array([yo["moment_mean"][0], mean["M_y"], 0.0]),
            "force_static": self._static[0].copy() if self._static else np.zeros(3),
            "moment_static": self._static[1].copy() if self._static else np.zeros(3),
        }
        probes = read_table(self.root, "surfaceProbes", "alpha.concrete")
        m = self.case.mesh
        nz = m.cells_z
        last = probes[-1, 1:]
        for j, name in enumerate(self.case.sample_columns()):
            if name in ("left_wall", "right_wall"):
                out[f"eta_{name}"] = float(last[j * nz : (j + 1) * nz] @ m.dz - self.case.section.fill_height)
        return out


def _vector(acceleration: Any) -> np.ndarray:
    a = np.asarray(acceleration, dtype=float).reshape(-1)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ValueError("acceleration must be 3 finite components (a_x, a_y, a_z) [m/s^2]")
    return a
