"""Natural frequencies as the machine works: vs trolley position and vs fill level.

The trolley crosses the span (the beam stiffness k(x) under it changes) and the
hopper empties while it spreads (its mass falls); each map re-linearizes the model at
every point and records the undamped natural frequencies with their labels, each mode
followed from point to point by its shape (MAC), so that a line of the map is one mode.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence

import numpy as np
import scipy.optimize
import xarray as xr

from .modes import UnstableOperatingPoint, normal_modes
from .system import SecondOrderSystem
from .tracking import mac_matrix, track_modes

__all__ = ["frequency_map"]


def frequency_map(
    linearize_at: Callable[[float], SecondOrderSystem],
    values: Sequence[float],
    name: str,
    units: str,
    reference: tuple[np.ndarray, np.ndarray, Sequence[str]] | None = None,
    reference_at: float | None = None,
    skip_unstable: bool = False,
) -> xr.Dataset:
    """Undamped frequencies of ``linearize_at(v)`` for every ``v`` in ``values``.

    Returns a dataset with ``natural_frequency(name, normal_mode)`` [Hz] and
    ``mode_label(name, normal_mode)`` (``normal_mode`` 1-based); column j follows one mode from point to point
    (sorted by frequency at the first point, then tracked by the MAC between neighbouring
    points, :func:`~spreadsim.linear.tracking.track_modes`).

    Also ``{name}_tracking_mac(name, normal_mode)``, the MAC of each track between a
    point and the one before (1 at the first); the attribute ``events`` (JSON) lists the
    crossings and veerings (``kind``, ``point`` index, the two tracks, 1-based). With
    ``reference = (shapes, M, names)`` (the operating point's normal modes, their mass
    matrix and names) each track is named ``{name}_track_name(normal_mode)`` after the
    reference mode it matches (MAC, optimal assignment) at the point nearest to
    ``reference_at``, with that MAC in ``{name}_track_name_mac``.

    ``skip_unstable``: a point whose linear model is unstable
    (:class:`~spreadsim.linear.modes.UnstableOperatingPoint`) is left out of the map, and
    listed with the reason in the attribute ``left_out`` (JSON: ``[{name: v, "reason": ...}]``);
    otherwise the error propagates. Raises ``UnstableOperatingPoint`` when no point is left,
    ``ValueError`` when two points have different coordinates.
    """
    systems, points, kept, left_out = [], [], [], []
    last: UnstableOperatingPoint | None = None
    for v in values:
        system = linearize_at(float(v))
        if systems and system.coordinates != systems[0].coordinates:
            differ = sorted(set(system.coordinates) ^ set(systems[0].coordinates))
            raise ValueError(
                f"frequency_map: the linear model at {name} = {v:g} has other coordinates than at {kept[0]:g} "
                f"({', '.join(differ) or 'same names, another order'}); "
                "modes in different coordinates cannot be tracked"
            )
        try:
            modes = normal_modes(system)
        except UnstableOperatingPoint as exc:
            if not skip_unstable:
                raise
            left_out.append({name: float(v), "reason": str(exc)})
            last = exc
            continue
        systems.append(system)
        points.append(modes)
        kept.append(float(v))
    if not kept:
        if last is None:
            raise ValueError(f"frequency_map: no {name} values")
        raise UnstableOperatingPoint(f"unstable at every {name} of the map: {last}", last.omega_squared)
    values = kept
    tracks = track_modes([m.shapes for m in points], [s.M for s in systems], [m.frequencies_hz for m in points])
    freqs = tracks.frequencies
    labels = [[m.labels[i] for i in tracks.order[p]] for p, m in enumerate(points)]
    ds = xr.Dataset(
        {
            "natural_frequency": ((name, "normal_mode"), np.array(freqs), {"units": "Hz"}),
            "mode_label": ((name, "normal_mode"), np.array(labels, dtype=str)),
        },
        coords={
            name: (name, np.asarray(values, dtype=float), {"units": units}),
            "normal_mode": np.arange(1, len(freqs[0]) + 1),
        },
    )
    ds[f"{name}_tracking_mac"] = (
        (name, "normal_mode"),
        tracks.mac,
        {"units": "1", "long_name": f"MAC of each tracked mode with the previous {name}"},
    )
    ds.attrs["left_out"] = json.dumps(left_out)
    ds.attrs["events"] = json.dumps(
        [{"kind": e.kind, "point": e.point, "tracks": [e.tracks[0] + 1, e.tracks[1] + 1]} for e in tracks.events]
    )
    if reference is not None:
        shapes, mass, ref_names = reference
        p = int(
            np.argmin(np.abs(np.asarray(values, dtype=float) - (values[0] if reference_at is None else reference_at)))
        )
        if shapes.shape[0] == systems[p].n:
            mac = mac_matrix(points[p].shapes[:, tracks.order[p]], shapes, 0.5 * (systems[p].M + mass))
            rows, cols = scipy.optimize.linear_sum_assignment(-mac)
            track_names = [str(labels[p][j]) for j in range(len(labels[p]))]
            quality = np.zeros(len(track_names))
            for j, i in zip(rows, cols):
                track_names[j], quality[j] = str(ref_names[i]), mac[j, i]
            ds[f"{name}_track_name"] = (
                "normal_mode",
                np.array(track_names, dtype=str),
                {"units": "1", "long_name": "name of each tracked mode (at the operating point)"},
            )
            ds[f"{name}_track_name_mac"] = (
                "normal_mode",
                quality,
                {"units": "1", "long_name": "MAC of the tracked mode with the named operating-point mode"},
            )
    return ds
