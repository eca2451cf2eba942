"""Figures and ParaView files of a multibody run (kept apart from the solver; matplotlib lazily)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape as xml_escape

import numpy as np
import xarray as xr

from spreadsim.multibody.flexbody import FlexibleBeam
from spreadsim.scenario import Scenario
from spreadsim.vibration.naming import NumberedMode, mode_file_name

from .save import save_figure

__all__ = ["plot_routes", "plot_multibody", "write_vtu_series", "write_machine_outputs", "write_mode_shapes"]


def plot_routes(runs: dict[str, xr.Dataset], folder: Path) -> Path:
    """Write ``routes.png``: the hopper sway angle θ_x [°] over time of each coupling route
    (``runs``: label -> the run's series) on one axis, and below it each route's difference
    from the last one (the reference, the headline run) [°]."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    labels = list(runs)
    ref = runs[labels[-1]]
    t_ref = ref["t"].values
    styles = ["-", "--", ":", "-."]
    for k, (label, ds) in enumerate(runs.items()):
        th = np.degrees(ds["theta_x"].values)
        top.plot(ds["t"].values, th, styles[k % len(styles)], label=label, lw=1.6 if k == len(runs) - 1 else 1.2)
        if label != labels[-1]:
            diff = np.interp(t_ref, ds["t"].values, th) - np.degrees(ref["theta_x"].values)
            bottom.plot(t_ref, diff, styles[k % len(styles)], label=f"{label} − {labels[-1]}")
    top.set_ylabel("sway angle θ_x [°]")
    top.grid(alpha=0.3)
    top.set_title("Hopper sway of the coupling routes on the same move")
    fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", ncols=len(runs), fontsize=8)
    bottom.set_ylabel("difference [°]")
    bottom.set_xlabel("time t [s]")
    bottom.margins(y=0.3)
    bottom.legend(loc="upper left", fontsize=8, ncols=max(1, len(runs) - 1))
    bottom.grid(alpha=0.3)
    return save_figure(fig, Path(folder) / "routes.png")


def plot_multibody(ds: xr.Dataset, folder: Path) -> list[Path]:
    """Write ``motion.png``, ``sway.png``, ``drives.png``, ``contacts.png`` and, for flexible
    beams, ``deflection.png`` into ``folder``; returns the paths.

    Parameters
    ----------
    ds
        The run's series (:meth:`~spreadsim.multibody.subsystem.MultibodySubsystem.collect`).
    folder
        Where the figures go (PNG, and SVG beside them).

    Returns
    -------
    list of Path
        The PNG files written, in the order above.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    t = ds["t"].values
    figures = [("motion.png", _motion_figure), ("sway.png", _sway_figure)]
    if "motor_torque" in ds:  # rigid-drive runs have no motors
        figures.append(("drives.png", _drives_figure))
    figures.append(("contacts.png", _contacts_figure))
    if "rail_deflection" in ds:  # flexible beams only
        figures.append(("deflection.png", _deflection_figure))
    paths = []
    for name, draw in figures:
        fig = draw(plt, ds, t)
        p = folder / name
        fig.tight_layout()
        save_figure(fig, p)
        plt.close(fig)
        paths.append(p)
    return paths


def _motion_figure(plt: Any, ds: xr.Dataset, t: np.ndarray) -> Any:
    """Trolley and cart position and speed, hopper acceleration over time."""
    fig, ax = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    ax[0].plot(t, ds["trolley_x"], label="trolley x")
    ax[0].plot(t, ds["cart_y"], label="cart y")
    ax[0].set_ylabel("position [m]")
    ax[1].plot(t, ds["trolley_x_dot"], label="trolley")
    ax[1].plot(t, ds["cart_y_dot"], label="cart")
    ax[1].set_ylabel("speed [m/s]")
    ax[2].plot(t, ds["hopper_x_ddot"], label="hopper a_x")
    ax[2].plot(t, ds["hopper_z_ddot"], label="hopper a_z")
    ax[2].set_ylabel("acceleration [m/s²]")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.legend(loc="best", fontsize=8)
        a.grid(alpha=0.3)
    return fig


def _sway_figure(plt: Any, ds: xr.Dataset, t: np.ndarray) -> Any:
    """The hopper's two sway angles over time."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, np.degrees(ds["theta_x"]), label="θx")
    ax.plot(t, np.degrees(ds["theta_y"]), label="θy")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("sway [deg]")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def _drives_figure(plt: Any, ds: xr.Dataset, t: np.ndarray) -> Any:
    """Torque and rack force of every drive motor over time."""
    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for name in ds["motor"].values:
        ax[0].plot(t, ds["motor_torque"].sel(motor=name), label=str(name))
        ax[1].plot(t, ds["rack_force"].sel(motor=name) / 1e3, label=str(name))
    ax[0].set_ylabel("motor torque [N m]")
    ax[1].set_ylabel("rack force [kN]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    return fig


def _contacts_figure(plt: Any, ds: xr.Dataset, t: np.ndarray) -> Any:
    """Normal forces of the trolley wheels and of the cart wheels over time."""
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for variable, dim, a, title in (
        ("wheel_force_z", "wheel", ax[0], "trolley wheels on the beams' rails"),
        ("cart_wheel_force_z", "cart_wheel", ax[1], "cart wheels on the frame rails"),
    ):
        for w in ds[dim].values:
            a.plot(t, ds[variable].sel({dim: w}) / 1e3, label=str(w))
        a.set_ylabel("normal force [kN]")
        a.set_title(title, fontsize=9)
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[1].set_xlabel("t [s]")
    return fig


def _deflection_figure(plt: Any, ds: xr.Dataset, t: np.ndarray) -> Any:
    """Rail deflection along both beams at the instant of the largest one, and each beam's
    largest deflection over time."""
    uz = ds["rail_deflection"].values
    fig, ax = plt.subplots(2, 1, figsize=(7, 6))
    i = int(np.argmin(uz.min(axis=(1, 2))))
    for b, name in enumerate(ds["beam"].values):
        ax[0].plot(ds["station_x"], uz[i, b] * 1e3, label=f"{name} beam, t = {t[i]:.2f} s")
        ax[1].plot(t, uz[:, b].min(axis=1) * 1e3, label=f"{name} beam, min over span")
    ax[0].set_xlabel("x along the beam [m]")
    ax[0].set_ylabel("rail deflection [mm]")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("max deflection [mm]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    return fig


def write_vtu_series(motion: Any, folder: Path) -> Path:
    """The whole machine at the samples ``motion.frames`` as one ``.vtu`` file each
    (``machine_NNNN.vtu``: beams, trolley, wheels, hanger, hopper, concrete, cart,
    frame rails; :meth:`~spreadsim.multibody.scene.MachineMotion.mesh`) and a
    ``machine.pvd`` collection of them for ParaView (its time: the sample's).

    Parameters
    ----------
    motion
        :class:`~spreadsim.multibody.scene.MachineMotion` of the run.
    folder
        Where the files go (made if missing).
    """
    import meshio

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for j, i in enumerate(motion.frames):
        points, cells, cell_data, point_data = motion.mesh(int(i))
        name = f"machine_{j:04d}.vtu"
        meshio.write(
            folder / name,
            meshio.Mesh(
                points,
                cells,
                point_data=point_data,
                cell_data=cell_data,
                field_data={"time_s": np.array([motion.t[i]])},
            ),
        )
        entries.append(f'    <DataSet timestep="{motion.t[i]:.6g}" part="0" file="{name}"/>')
    return _write_pvd(folder / "machine.pvd", entries)


def write_machine_outputs(
    scenario: Scenario, ds: xr.Dataset, flex: list[FlexibleBeam] | None, folder: Path, surface: Any = None
) -> dict[str, Any]:
    """The machine in motion and the beam stress of a run, into ``folder``.

    Writes ``machine.gif`` (:func:`spreadsim.plot.machine_motion.machine_animation`),
    ``vtu/machine_NNNN.vtu`` + ``vtu/machine.pvd`` (every part, :func:`write_vtu_series`)
    and, for flexible beams, ``stress.png`` (:func:`spreadsim.plot.stress.stress_figure`)
    and ``vtu/stress_worst.vtu`` (both beams at the worst instant,
    :func:`~spreadsim.multibody.stress.write_stress_vtu`).

    Parameters
    ----------
    surface
        :class:`~spreadsim.multibody.scene.ConcreteSurface` from the slosh stage, or None.

    Returns
    -------
    dict
        For the summary: ``files`` written (relative to ``folder``), the animation's
        ``frames``, ``frame_times_s`` (first, last), ``deflection_scale`` and what its
        ``concrete`` shows; ``stress_max_Pa`` of the field.
    """
    from spreadsim.multibody.scene import MachineMotion

    from .machine_motion import machine_animation

    folder = Path(folder)
    motion = MachineMotion(scenario, ds, flex, surface)
    files = []
    if machine_animation(motion, folder / "machine.gif") is not None:
        files.append("machine.gif")
    write_vtu_series(motion, folder / "vtu")
    files.append("vtu/machine.pvd")
    info: dict[str, Any] = {
        "frames": int(len(motion.frames)),
        "frame_times_s": [float(motion.t[motion.frames[0]]), float(motion.t[motion.frames[-1]])],
        "deflection_scale": motion.scale,
        "deflection_scale_note": (
            "beam deformation and the trolley's and cart's bounce and tilt drawn this many times; "
            "travel and sway true to scale"
        ),
        "concrete": surface.describe() if surface is not None else "not drawn: no free surface from the slosh stage",
    }
    if flex:
        from spreadsim.multibody.stress import stress_at_worst_instant, write_stress_vtu

        from .stress import stress_figure

        stress = stress_at_worst_instant(flex, ds)
        stress_figure(stress, flex, folder / "stress.png")
        write_stress_vtu(stress, flex, motion.beam_offset, folder / "vtu" / "stress_worst.vtu")
        files += ["stress.png", "vtu/stress_worst.vtu"]
        info["stress_max_Pa"] = stress.max_von_mises
        info["stress_time_s"] = stress.time
    info["files"] = files
    return info


def _rotated_offset(angles: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Displacement ``θ × r`` of points at ``offset`` (n, 3) from a small frame rotation ``θ``."""
    return np.cross(np.asarray(angles, dtype=float)[None, :], offset)


def write_mode_shapes(
    linearization: Any,
    shapes: np.ndarray,
    modes: Sequence[NumberedMode],
    folder: Path,
    max_modes: int = 20,
) -> Path:
    """Mode shapes of the linearized multibody model as ``.vtu`` files and a ``modes.pvd``
    collection (ParaView: *Warp By Vector* on ``displacement``; the collection's time is
    the mode number).

    Each file holds the two beams' meshes (deformed by their frame's motion and modal
    coordinates), the trolley, hopper and cart as points and the hanger as a line; the
    displacement is scaled to 1 m at the largest point of the mode. The file names
    (:func:`~spreadsim.vibration.naming.mode_file_name`) and the collection (time: the
    number, ``name``) carry the number, name and frequency of ``modes``: those of
    ``modes.csv``. (meshio's ``.vtu`` writer drops field data, so the files hold none.)

    Parameters
    ----------
    linearization
        :class:`~spreadsim.multibody.linearize.MultibodyLinearization`.
    shapes : (n_i, n_modes), real or complex
        Mode shapes in the independent coordinates (``DampedModes.shapes``: the real part,
        largest entry 1, is drawn).
    modes
        The modes of the columns of ``shapes`` (:func:`~spreadsim.vibration.naming.numbered_modes`).
    max_modes
        Write the first ``max_modes`` oscillatory modes.
    """
    import meshio

    lin = linearization
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    beams = lin.beams or []
    offsets, points = [], []
    for k, fb in enumerate(beams):
        offsets.append(sum(len(b.nodes) for b in beams[:k]))
        points.append(fb.nodes + lin.beam_offset[k])
    n_mesh = sum(len(b.nodes) for b in beams)
    names = list(lin.points)
    ref = (
        np.vstack(points + [np.array([lin.points[nm][0] for nm in names])])
        if points
        else np.array([lin.points[nm][0] for nm in names])
    )
    cells: list[tuple[str, np.ndarray]] = []
    if beams:
        cells.append(("hexahedron", np.vstack([fb.elements + off for fb, off in zip(beams, offsets)])))
    cells.append(("vertex", (n_mesh + np.arange(len(names)))[:, None]))
    cells.append(("line", np.array([[n_mesh + names.index("trolley"), n_mesh + names.index("hopper")]])))
    entries = []
    picked = [m for m in modes if m.kind == "oscillatory"][:max_modes]
    width = max(2, len(str(max((m.number for m in picked), default=1))))
    for mode in picked:
        # coordinates beyond the model's (slosh) are not drawn
        q = lin.T @ np.real(shapes[: lin.T.shape[1], mode.column])
        u = np.zeros_like(ref)
        for k, fb in enumerate(beams):
            frame = q[lin.beam_frame_index[k]]
            local = (fb.mode_basis @ q[lin.beam_modal_index[k]]).reshape(-1, 3)
            sl = slice(offsets[k], offsets[k] + len(fb.nodes))
            u[sl] = frame[:3] + _rotated_offset(frame[3:6], fb.nodes) + local
        for m, nm in enumerate(names):
            u[n_mesh + m] = q[lin.points[nm][1]]
        scale = np.abs(u).max()
        u = u / scale if scale > 0 else u
        name = mode_file_name(mode, width)
        meshio.write(folder / name, meshio.Mesh(ref, cells, point_data={"displacement": u}))
        entries.append(
            f'    <DataSet timestep="{mode.number}" part="0" file="{xml_escape(name, _QUOTE)}" '
            f'name="{xml_escape(mode.name, _QUOTE)}"/>'
        )
    return _write_pvd(folder / "modes.pvd", entries)


#: the double quote escaped in XML attribute values (besides &, <, >)
_QUOTE = {'"': "&quot;"}


def _write_pvd(path: Path, entries: list[str]) -> Path:
    """A ParaView collection file listing ``entries`` (``<DataSet .../>`` lines)."""
    path.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries)
        + "\n  </Collection>\n</VTKFile>\n",
        encoding="utf-8",
    )
    return path
