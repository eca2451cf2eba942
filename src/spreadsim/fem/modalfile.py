"""The open modal file: a flexible body as a NumPy ``.npz`` archive (see docs/modal-file.md).

It plays the role of Adams' modal neutral file (MNF): mesh, interface nodes, the
Craig-Bampton reduced mass and stiffness and its basis shapes, the normal modes of the
supported beam with modal stresses, material, units and provenance. Every entry is a
plain array (text entries are 0-d unicode arrays, metadata is JSON text), so the file is
read with ``numpy.load(path)`` alone, without spreadsim and without pickle.
"""

from __future__ import annotations

import json
import math
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.errors import InputFileError, SpreadsimError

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


class _Invalid(Exception):
    """What is wrong with the entries of a modal file (one line)."""


#: Relative asymmetry accepted in the reduced matrices (rounding of ``T^T M T``).
SYMMETRY_TOLERANCE = 1e-6
#: Most negative eigenvalue of the reduced stiffness accepted, relative to the largest
#: (the six rigid-body modes of the free-free reduction are zero to rounding).
RIGID_MODE_TOLERANCE = 1e-6


def _check(data: dict[str, Any]) -> None:
    """Entries, kinds, ranks, shapes against each other, then the physics of the numbers.

    Raises
    ------
    _Invalid
        Naming the entry and what is wrong with it.
    """
    missing = sorted(set(REQUIRED) - set(data))
    if missing:
        raise _Invalid(f"missing entries {missing}")
    for key, (kind, ndim) in {**REQUIRED, **{k: v for k, v in OPTIONAL.items() if k in data}}.items():
        if kind == "json":
            if not isinstance(data[key], dict):
                raise _Invalid(f"{key} must be a dict")
            continue
        arr = np.asarray(data[key])
        if arr.ndim != ndim or (arr.size and arr.dtype.kind != kind and not (kind == "i" and arr.dtype.kind == "u")):
            raise _Invalid(f"{key} must be a {ndim}-D array of kind {kind!r}, got {arr.dtype} shape {arr.shape}")
    n_nodes = np.asarray(data["nodes"]).shape[0]
    n_red = np.asarray(data["reduced_stiffness"]).shape[0]
    n_el = np.asarray(data["elements"]).shape[0]
    checks = [
        (np.asarray(data["nodes"]).shape[1:] == (3,), "nodes shape"),
        (np.asarray(data["elements"]).shape[1:] == (8,), "elements shape"),
        (np.asarray(data["reduced_stiffness"]).shape == (n_red, n_red), "reduced_stiffness shape"),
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
        (
            np.asarray(data["mode_shapes"]).shape[2:] == np.asarray(data["frequencies_hz"]).shape,
            "mode_shapes mode count",
        ),
        (np.asarray(data["effective_mass"]).shape == (len(data["frequencies_hz"]), 6), "effective_mass shape"),
        (np.asarray(data["element_part"]).shape == (n_el,), "element_part length"),
        (np.asarray(data["elements"]).max(initial=-1) < n_nodes, "elements refer to nodes"),
        (np.asarray(data["elements"]).min(initial=0) >= 0, "elements refer to nodes (negative index)"),
        (
            np.all(
                (np.asarray(data["element_part"]) >= 0) & (np.asarray(data["element_part"]) < len(data["part_names"]))
            ),
            "element_part refers to part_names",
        ),
        (len(set(map(str, data["boundary_labels"]))) == len(data["boundary_labels"]), "boundary_labels (repeated)"),
    ]
    for ok, what in checks:
        if not ok:
            raise _Invalid(f"inconsistent {what}")
    _check_physics(data)


def _check_physics(data: dict[str, Any]) -> None:
    """Finite numbers, a symmetric positive definite reduced mass, a symmetric positive
    semi-definite reduced stiffness, positive frequencies, non-negative effective masses
    and a material and geometry that a beam can have."""
    for key, (kind, _) in {**REQUIRED, **OPTIONAL}.items():
        if kind == "f" and key in data and not np.all(np.isfinite(data[key])):
            raise _Invalid(f"{key} holds values that are not finite (NaN or infinity)")
    mass = np.asarray(data["reduced_mass"], dtype=float)
    stiffness = np.asarray(data["reduced_stiffness"], dtype=float)
    for key, mat in (("reduced_mass", mass), ("reduced_stiffness", stiffness)):
        scale = float(np.abs(mat).max(initial=0.0))
        if scale == 0.0:
            raise _Invalid(f"{key} is zero")
        asym = float(np.abs(mat - mat.T).max(initial=0.0)) / scale
        if asym > SYMMETRY_TOLERANCE:
            raise _Invalid(f"{key} is not symmetric (largest |A - A^T| is {asym:.3g} of the largest entry)")
    try:
        np.linalg.cholesky(mass)
    except np.linalg.LinAlgError:
        lowest = float(np.linalg.eigvalsh(mass)[0])
        raise _Invalid(
            f"reduced_mass is not positive definite (lowest eigenvalue {lowest:.6g}): no body has such a mass matrix"
        ) from None
    eig = np.linalg.eigvalsh(stiffness)
    if eig[0] < -RIGID_MODE_TOLERANCE * max(abs(eig[-1]), abs(eig[0])):
        raise _Invalid(f"reduced_stiffness is not positive semi-definite (lowest eigenvalue {eig[0]:.6g})")
    for key in ("frequencies_hz", "fixed_interface_hz"):
        values = np.asarray(data[key], dtype=float)
        if np.any(values <= 0.0):
            raise _Invalid(f"{key} holds {float(values.min()):g} Hz: natural frequencies must be positive")
    eff = np.asarray(data["effective_mass"], dtype=float)
    if eff.size and eff.min() < -1e-9 * max(1.0, float(np.abs(eff).max())):
        raise _Invalid(f"effective_mass holds {float(eff.min()):g}: effective masses are not negative")
    material, model = data["material"], data["model"]
    for key, low, high in (("E", 0.0, None), ("rho", 0.0, None), ("yield_strength", 0.0, None), ("nu", -1.0, 0.5)):
        value = material.get(key)
        if not _number(value) or not value > low or (high is not None and not value < high):
            bounds = f"> {low:g}" if high is None else f"in ({low:g}, {high:g})"
            raise _Invalid(f"material {key} = {value!r}: must be a number {bounds}")
    rail = model.get("rail_line")
    if not _number(model.get("span_m")) or not model["span_m"] > 0.0:
        raise _Invalid(f"model span_m = {model.get('span_m')!r}: must be a positive number of metres")
    if not isinstance(rail, dict) or not all(_number(rail.get(k)) for k in ("y_m", "z_m")):
        raise _Invalid(f"model rail_line = {rail!r}: must be {{'y_m': number, 'z_m': number}}")


def _number(value: Any) -> bool:
    """A finite int or float (not a bool, not text)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def write_modal_file(path: str | Path, data: dict[str, Any]) -> Path:
    """Write a modal file (``.npz``, compressed) after checking entries and shapes.

    Parameters
    ----------
    path
        Target file; ``.npz`` is appended if missing.
    data
        All entries of :data:`REQUIRED` (arrays, or dicts for the JSON entries).
    """
    try:
        _check(data)
    except _Invalid as exc:
        raise SpreadsimError(f"modal file: {exc}") from None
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
    """Read a modal file written by :func:`write_modal_file` (no pickle; JSON entries as dicts).

    Every entry is checked as :func:`write_modal_file` checks it, and the numbers for
    physical sense (finite; symmetric positive definite ``reduced_mass``; symmetric
    positive semi-definite ``reduced_stiffness``; positive frequencies; non-negative
    effective masses; positive E, rho and yield strength).

    Raises
    ------
    InputFileError
        One line naming the file and what is wrong with it.
    """
    p = Path(path)
    raw = _read_archive(p)
    fmt = raw.get("format")
    if fmt is None or fmt.dtype.kind != "U" or fmt.ndim != 0 or str(fmt) != FORMAT_NAME:
        raise InputFileError(p, f"not a {FORMAT_NAME} file (its 'format' entry is not {FORMAT_NAME!r})")
    version = raw.get("format_version")
    if version is None or version.ndim != 0 or version.dtype.kind not in "iu":
        raise InputFileError(p, "format_version must be an integer")
    if not 1 <= int(version) <= FORMAT_VERSION:
        raise InputFileError(
            p, f"format version {int(version)} is not one this spreadsim reads (1 to {FORMAT_VERSION})"
        )
    data: dict[str, Any] = {}
    for key, value in raw.items():
        if key in ("format", "format_version"):
            continue
        kind = REQUIRED.get(key, ("", -1))[0]
        if kind == "json":
            if value.ndim != 0 or value.dtype.kind != "U":
                raise InputFileError(p, f"{key} must be JSON text in a 0-d string array")
            try:
                data[key] = json.loads(str(value))
            except ValueError as exc:
                raise InputFileError(p, f"{key} is not valid JSON ({exc})") from None
        else:
            data[key] = value
    try:
        _check(data)
    except _Invalid as exc:
        raise InputFileError(p, str(exc)) from None
    return data


#: The first bytes of a zip archive (an ``.npz`` file is one) and of a single ``.npy`` array.
_ZIP_MAGIC = b"PK\x03\x04"
_NPY_MAGIC = b"\x93NUMPY"


def _read_archive(p: Path) -> dict[str, np.ndarray]:
    """The arrays of the ``.npz`` archive ``p``, or an :class:`InputFileError` saying why not."""
    try:
        with open(p, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise InputFileError(p, f"cannot read the modal file: {exc.strerror or exc}") from None
    if not head:
        raise InputFileError(p, "the file is empty, not a modal file (a NumPy .npz archive)")
    if head.startswith(_NPY_MAGIC):
        raise InputFileError(p, "a single NumPy array (.npy), not a modal file (a NumPy .npz archive of arrays)")
    if not head.startswith(_ZIP_MAGIC):
        raise InputFileError(p, "not a modal file: not a NumPy .npz archive (a zip of .npy arrays)")
    raw: dict[str, np.ndarray] = {}
    key = ""
    try:
        with np.load(p, allow_pickle=False) as z:
            for key in z.files:
                raw[key] = z[key]
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, struct.error) as exc:
        where = f" (entry {key!r})" if key else ""
        raise InputFileError(p, f"the .npz archive is damaged or truncated{where}: {exc}") from None
    except ValueError as exc:
        if "pickle" in str(exc):
            raise InputFileError(
                p, f"entry {key!r} holds Python objects, which a modal file never does (spreadsim loads no pickle)"
            ) from None
        raise InputFileError(p, f"entry {key!r} is not a readable NumPy array: {exc}") from None
    except OSError as exc:
        raise InputFileError(p, f"cannot read the modal file: {exc}") from None
    return raw
