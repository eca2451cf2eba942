"""The beams' stress field at the worst instant of a multibody run.

The element-centroid stresses of a flexible beam are linear in its reduced coordinates:
``σ_e = cb_stress[e] @ q`` (Voigt ``xx yy zz yz xz xy`` [Pa], the modal file's
Craig-Bampton modal stresses); their von Mises stress is
:func:`~spreadsim.multibody.flexbody.von_mises`. :func:`stress_at_worst_instant` gives
both beams' fields at the sample where the largest von Mises stress of the run occurs
(the instant of ``summary["stress"]``, :func:`spreadsim.multibody.results.beam_stress`).
No plotting here (:func:`spreadsim.plot.stress.stress_figure`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from .flexbody import FlexibleBeam, von_mises

__all__ = ["BeamStress", "stress_field", "stress_at_worst_instant", "write_stress_vtu"]

#: Voigt order of the stress components
VOIGT = ("xx", "yy", "zz", "yz", "xz", "xy")


def stress_field(beam: FlexibleBeam, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element-centroid stresses (n_e, 6) [Pa] and their von Mises stress (n_e,) [Pa] of
    ``beam`` at reduced coordinates ``q``."""
    sigma = np.asarray(beam.cb_stress) @ np.asarray(q, dtype=float)
    return sigma, von_mises(sigma)


@dataclass(frozen=True)
class BeamStress:
    """Both beams' stress fields at one sample of a run.

    Attributes
    ----------
    time : float
        The sample's time [s]; ``index`` its index in the run's ``t``.
    beam : int
        The beam holding the largest von Mises stress (0 left, 1 right); ``element`` its element.
    sigma : list of (n_e, 6)
        Element-centroid stresses of each beam [Pa].
    von_mises : list of (n_e,)
        Their von Mises stresses [Pa].
    q : list of (n_q,)
        Each beam's reduced coordinates at the sample.
    yield_strength : float
        Material yield strength [Pa].
    trolley_x : float
        Trolley position at the sample [m] (NaN if not recorded).
    """

    time: float
    index: int
    beam: int
    element: int
    sigma: list[np.ndarray]
    von_mises: list[np.ndarray]
    q: list[np.ndarray]
    yield_strength: float
    trolley_x: float = float("nan")

    @property
    def max_von_mises(self) -> float:
        """The largest von Mises stress of both beams at the sample [Pa]."""
        return float(self.von_mises[self.beam][self.element])

    @property
    def utilization(self) -> float:
        """:attr:`max_von_mises` over the yield strength."""
        return self.max_von_mises / self.yield_strength


def stress_at_worst_instant(flex: list[FlexibleBeam], ds: xr.Dataset, chunk: int = 100) -> BeamStress:
    """Both beams' stress fields at the sample with the largest von Mises stress of the run.

    Parameters
    ----------
    flex
        The two flexible beams of the run.
    ds
        The run's dataset (``t``, ``beam0_q``, ``beam1_q``, ``trolley_x``).
    chunk
        Samples evaluated at a time (memory).
    """
    best = (-1.0, 0, 0, 0)
    for k, fb in enumerate(flex):
        q = np.asarray(ds[f"beam{k}_q"].values, dtype=float)
        for start in range(0, len(q), chunk):  # (samples, elements, 6) a chunk at a time
            vm = von_mises(np.einsum("eiq,tq->tei", fb.cb_stress, q[start : start + chunk]))
            i, e = np.unravel_index(int(np.argmax(vm)), vm.shape)
            if vm[i, e] > best[0]:
                best = (float(vm[i, e]), start + int(i), k, int(e))
    _, i, k, e = best
    fields = [stress_field(fb, ds[f"beam{b}_q"].values[i]) for b, fb in enumerate(flex)]
    x = float(ds["trolley_x"].values[i]) if "trolley_x" in ds else float("nan")
    return BeamStress(
        time=float(ds["t"].values[i]),
        index=i,
        beam=k,
        element=e,
        sigma=[f[0] for f in fields],
        von_mises=[f[1] for f in fields],
        q=[np.asarray(ds[f"beam{b}_q"].values[i], dtype=float) for b in range(len(flex))],
        yield_strength=flex[k].yield_strength,
        trolley_x=x,
    )


def write_stress_vtu(stress: BeamStress, flex: list[FlexibleBeam], offsets: list[np.ndarray], path: str | Path) -> Path:
    """Both beams at the worst instant as one ``.vtu``: hexahedra at their world position
    (``offsets``: each mesh's origin [m]), undeformed, with point data ``displacement``
    [m] and cell data ``von_mises`` and ``sigma_xx`` ... ``sigma_xy`` [Pa] and ``beam``
    (0 left, 1 right)."""
    import meshio

    points, cells, disp, vm, beam = [], [], [], [], []
    sig: list[np.ndarray] = []
    n = 0
    for k, fb in enumerate(flex):
        points.append(fb.nodes + offsets[k])
        disp.append((fb.mode_basis @ stress.q[k]).reshape(-1, 3))
        cells.append(fb.elements + n)
        vm.append(stress.von_mises[k])
        sig.append(stress.sigma[k])
        beam.append(np.full(len(fb.elements), k, dtype=np.int32))
        n += len(fb.nodes)
    s = np.vstack(sig)
    cell_data = {
        "von_mises": [np.concatenate(vm)],
        "beam": [np.concatenate(beam)],
        **{f"sigma_{c}": [s[:, j]] for j, c in enumerate(VOIGT)},
    }
    path = Path(path)
    meshio.write(
        path,
        meshio.Mesh(
            np.vstack(points),
            [("hexahedron", np.vstack(cells))],
            point_data={"displacement": np.vstack(disp)},
            cell_data=cell_data,
            field_data={"time_s": np.array([stress.time])},
        ),
    )
    return path
