"""The open modal file: a flexible body as a NumPy ``.npz`` archive (see docs/modal-file.md).

It plays the role of Adams' modal neutral file (MNF): mesh, interface nodes, the
Craig-Bampton reduced mass and stiffness and its basis shapes, the normal modes of the
supported beam with modal stresses, material, units and provenance. Every entry is a
plain array (text entries are 0-d unicode arrays, metadata is JSON text), so the file is
read with ``numpy.load(path)`` alone, without spreadsim and without pickle.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.errors import SpreadsimError

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "REQUIRED", "OPTIONAL", "write_modal_file", "read_modal_file"]

FORMAT_NAME = "spreadsim-modal"
FORMAT_VERSION = 1

#: entry -> (dtype kind, number of dimensions); JSON entries have kind "json"
REQUIRED: dict[str, tuple[str, int]] = {
    "nodes": ("f", 2),
    "elements": ("i", 2),
    "element_part": ("i", 1),
    "part_names": ("U", 1),
    "interface_names": ("U", 1),
    "interface_coords": ("f", 2),
    "interface_node": ("i", 1),
    "boundary_labels": ("U", 1),
    "reduced_stiffness": ("f", 2),
    "reduced_mass": ("f", 2),
    "cb_shapes": ("f", 3),
    "interface_shapes": ("f", 3),
    "fixed_interface_hz": ("f", 1),
    "frequencies_hz": ("f", 1),
    "mode_shapes": ("f", 3),
    "mode_classes": ("U", 1),
    "effective_mass": ("f", 2),
    "modal_stress": ("f", 3),
    "rail_line_x": ("f", 1),
    "rail_line_shapes": ("f", 3),
    "material": ("json", 0),
    "units": ("json", 0),
    "provenance": ("json", 0),
    "model": ("json", 0),
}

#: entries checked when present (added within format version 1; the stage always writes them)
OPTIONAL: dict[str, tuple[str, int]] = {"cb_modal_stress": ("f", 3)}

UNITS = {"length": "m", "mass": "kg", "time": "s", "force": "N", "stress": "Pa", "angle": "rad", "frequency": "Hz"}


def _check(data: dict[str, Any]) -> None:
    missing = sorted(set(REQUIRED) - set(data))
    if missing:
        raise SpreadsimError(f"modal file: missing entries {missing}")
    for key, (kind, ndim) in {**REQUIRED, **{k: v for k, v in OPTIONAL.items() if k in data}}.items():
        if kind == "json":
            if not isinstance(data[key], dict):
                raise SpreadsimError(f"modal file: {key} must be a dict")
            continue
        arr = np.asarray(data[key])
        if arr.ndim != ndim or (arr.size and arr.dtype.kind != kind and not (kind == "i" and arr.dtype.kind == "u")):
            raise SpreadsimError(
                f"modal file: {key} must be a {ndim}-D array of kind {kind!r}, got {arr.dtype} shape {arr.shape}"
            )
    n_nodes = np.asarray(data["nodes"]).shape[0]
    n_red = np.asarray(data["reduced_stiffness"]).shape[0]
    n_el = np.asarray(data["elements"]).shape[0]
    checks = [
        (np.asarray(data["reduced_mass"]).shape == (n_red, n_red), "reduced_mass shape"),
        (np.asarray(data["cb_shapes"]).shape == (n_nodes, 3, n_red), "cb_shapes shape"),
        (np.asarray(data["interface_shapes"]).shape[1:] == (6, n_red), "interface_shapes shape"),
        (len(data["boundary_labels"]) <= n_red, "boundary_labels length"),
        (np.asarray(data["mode_shapes"]).shape[:2] == (n_nodes, 3), "mode_shapes shape"),
        (np.asarray(data["modal_stress"]).shape[:2] == (n_el, 6), "modal_stress shape"),
        (
            "cb_modal_stress" not in data or np.asarray(data["cb_modal_stress"]).shape == (n_el, 6, n_red),
            "cb_modal_stress shape",
        ),
        (
            np.asarray(data["modal_stress"]).shape[2:] == np.asarray(data["frequencies_hz"]).shape,
            "modal_stress mode count",
        ),
        (np.asarray(data["elements"]).max(initial=-1) < n_nodes, "elements refer to nodes"),
    ]
    for ok, what in checks:
        if not ok:
            raise SpreadsimError(f"modal file: inconsistent {what}")


def write_modal_file(path: str | Path, data: dict[str, Any]) -> Path:
    """Write a modal file (``.npz``, compressed) after checking entries and shapes.

    Parameters
    ----------
    path
        Target file; ``.npz`` is appended if missing.
    data
        All entries of :data:`REQUIRED` (arrays, or dicts for the JSON entries).
    """
    _check(data)
    out: dict[str, np.ndarray] = {"format": np.array(FORMAT_NAME), "format_version": np.array(FORMAT_VERSION)}
    for key, value in data.items():
        kind = REQUIRED.get(key, ("", -1))[0]
        if kind == "json" or isinstance(value, dict):
            out[key] = np.array(json.dumps(value, sort_keys=True))
        else:
            out[key] = np.asarray(value)
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    np.savez_compressed(path, **out)
    return path


def read_modal_file(path: str | Path) -> dict[str, Any]:
    """Read a modal file written by :func:`write_modal_file` (no pickle; JSON entries as dicts)."""
    try:
        with np.load(Path(path), allow_pickle=False) as z:
            raw = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise SpreadsimError(f"cannot read modal file {path}: {exc}") from None
    if str(raw.get("format", "")) != FORMAT_NAME:
        raise SpreadsimError(f"{path} is not a {FORMAT_NAME} file")
    if int(raw["format_version"]) > FORMAT_VERSION:
        raise SpreadsimError(f"{path}: format version {int(raw['format_version'])} is newer than {FORMAT_VERSION}")
    data: dict[str, Any] = {}
    for key, value in raw.items():
        if key in ("format", "format_version"):
            continue
        kind = REQUIRED.get(key, ("", -1))[0]
        data[key] = json.loads(str(value)) if kind == "json" else value
    _check(data)
    return data
