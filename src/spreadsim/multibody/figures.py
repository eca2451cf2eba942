"""Figures and ParaView files of a multibody run (kept apart from the solver; matplotlib lazily)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .flexbody import FlexibleBeam, von_mises

__all__ = ["plot_multibody", "write_vtu_series"]


def plot_multibody(ds: xr.Dataset, folder: Path) -> list[Path]:
    """Write ``motion.png``, ``sway.png``, ``drives.png``, ``contacts.png`` and, for flexible
    beams, ``deflection.png`` into ``folder``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    t = ds["t"].values
    paths = []

    def save(fig: object, name: str) -> None:
        p = folder / name
        fig.tight_layout()  # type: ignore[attr-defined]
        fig.savefig(p, dpi=110)  # type: ignore[attr-defined]
        plt.close(fig)  # type: ignore[arg-type]
        paths.append(p)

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
    save(fig, "motion.png")

    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, np.degrees(ds["theta_x"]), label="θx")
    ax.plot(t, np.degrees(ds["theta_y"]), label="θy")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("sway [deg]")
    ax.legend()
    ax.grid(alpha=0.3)
    save(fig, "sway.png")

    if "motor_torque" in ds:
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
        save(fig, "drives.png")

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for w in ds["wheel"].values:
        ax.plot(t, ds["wheel_force_z"].sel(wheel=w) / 1e3, label=str(w))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel normal force [kN]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, "contacts.png")

    if "rail_deflection" in ds:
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
        save(fig, "deflection.png")
    return paths


def write_vtu_series(ds: xr.Dataset, flex: list[FlexibleBeam], folder: Path, gauge: float, frames: int = 40) -> Path:
    """Deformed beams as ``.vtu`` files (``frames`` instants) and a ``beams.pvd`` collection for ParaView."""
    import meshio

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t = ds["t"].values
    idx = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).astype(int))
    entries = []
    for k, fb in enumerate(flex):
        q = ds[f"beam{k}_q"].values
        offset = np.array([0.0, (-0.5 if k == 0 else 0.5) * gauge - fb.rail_y, -fb.rail_z])
        for j, i in enumerate(idx):
            u = (fb.mode_basis @ q[i]).reshape(-1, 3)
            stress = fb.cb_stress @ q[i]  # (n_e, 6)
            name = f"beam{k}_{j:04d}.vtu"
            meshio.write(
                folder / name,
                meshio.Mesh(fb.nodes + offset, [("hexahedron", fb.elements)], point_data={"displacement": u}, cell_data={"von_mises": [von_mises(stress)]}),
            )
            entries.append(f'    <DataSet timestep="{t[i]:.6g}" part="{k}" file="{name}"/>')
    pvd = folder / "beams.pvd"
    pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n' + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n", encoding="utf-8")
    return pvd
