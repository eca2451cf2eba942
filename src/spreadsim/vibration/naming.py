"""Names of modes from where their energy is, and the table of modes.

A mode is named by the part that holds most of its kinetic energy (the per-part mass
matrices of the energy tables, :attr:`SecondOrderSystem.mass_parts`) and by the
direction in which that part moves (the share of the part's kinetic energy carried by
each coordinate, grouped by the coordinate's direction): "hopper sway X", "trolley
bounce Z". Two rules come first: a rigid-body or overdamped mode that moves the whole
machine as one (MAC ≥ 0.9 with a rigid translation) is its travel ("rigid body (cart
travel Y)"), and a mode restored by
the hanging load (gravity, hanger) in which the hopper holds at least a fifth of the
kinetic energy is the hopper's sway or bounce, even where the trolley or cart swinging
against it moves more mass. A model can describe some modes better itself (the
multibody model projects its beams' deformation on their FE modes: "beams bending Z 1,
in phase") through a ``describe`` hook. Names are unique: the lowest of modes with the
same name keeps it; the others are told apart by the part holding most of their
potential energy (the stiffness parts), "hopper bounce Z [beams]", or by the part
moving most besides the named one, "... [with trolley]", and what still repeats gets
" (2)", " (3)", ... in frequency order. That part is reported beside every mode: it
tells a stiff contact mode ("trolley wheels on rails") from a working mode.

Without per-part matrices the coordinate label of :func:`~spreadsim.linear.modes.classify`
is used.

One numbering and one name per mode: :func:`numbered_modes` gives every damped mode its
1-based number (the order of ``modes.csv``: by natural frequency), its unique name and its
natural frequency, and every writer takes them from it -- ``modes.csv``,
``mode_table.csv``, ``modal_energy.csv``, ``vibration.nc`` (``mode``, ``mode_name``), the
summary and report, the figures and the mode-shape files (:func:`mode_file_name`).
"""

from __future__ import annotations

import re
import urllib.parse
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from spreadsim.linear.modes import DampedModes, NormalModes, classify
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.linear.tracking import mac_matrix

__all__ = [
    "NumberedMode",
    "numbered_modes",
    "mode_file_name",
    "read_mode_file_name",
    "ModeNames",
    "name_modes",
    "unique_names",
    "coordinate_direction",
    "part_motion_name",
    "mode_table",
    "match_normal_modes",
    "Describe",
    "name_results",
    "normal_mode_names",
    "write_mode_table",
    "MODE_TABLE_COLUMNS",
    "map_tracks",
    "track_names",
]

#: ``describe(shape, kinetic_shares, potential_shares) -> name or None``: a model's own
#: name of a mode (the shares: part -> share of the kinetic / potential energy); None
#: leaves it to the generic naming
Describe = Callable[[np.ndarray, Mapping[str, float], Mapping[str, float]], "str | None"]

#: direction of the analytic models' coordinates (theta_x swings the hopper along X)
_ANALYTIC_DIRECTIONS = {"x": "X", "y": "Y", "z": "Z", "l": "Z", "theta_x": "X", "theta_y": "Y", "theta_M": "rot X"}

#: direction by the last component of a dotted coordinate name (multibody)
_SUFFIX_DIRECTIONS = {
    "x": "X",
    "y": "Y",
    "z": "Z",
    "ux": "X",
    "uy": "Y",
    "uz": "Z",
    "rx": "rot X",
    "ry": "rot Y",
    "rz": "rot Z",
}

#: words of a part's motion in each direction
_PART_WORDS: dict[str, dict[str, str]] = {
    "hopper": {"X": "hopper sway X", "Y": "hopper sway Y", "Z": "hopper bounce Z"},
    "trolley": {
        "X": "trolley travel X",
        "Y": "trolley lateral Y",
        "Z": "trolley bounce Z",
        "rot X": "trolley roll",
        "rot Y": "trolley pitch",
        "rot Z": "trolley yaw",
    },
    "cart": {
        "X": "cart lateral X",
        "Y": "cart travel Y",
        "Z": "cart bounce Z",
        "rot X": "cart roll",
        "rot Y": "cart pitch",
        "rot Z": "cart yaw",
    },
    "beam": {
        "X": "axial X",
        "Y": "bending Y",
        "Z": "bending Z",
        "rot X": "torsion",
        "rot Y": "bending Z",
        "rot Z": "bending Y",
    },
    "drive lines": {"X": "trolley drive line X", "Y": "cart drive line Y"},
    "trolley wheels (spin)": {"X": "trolley travel X"},
}


def coordinate_direction(name: str) -> str | None:
    """Direction ("X", "Y", "Z", "rot X", ...) in which coordinate ``name`` moves its part, or None."""
    if name in _ANALYTIC_DIRECTIONS:
        return _ANALYTIC_DIRECTIONS[name]
    head, _, tail = name.partition(".")
    if head.startswith(("wheel_", "motor_trolley")):
        return "X"
    if head.startswith("motor_cart"):
        return "Y"
    if name.startswith("slosh_"):
        return name[len("slosh_")].upper() if len(name) > len("slosh_") and name[len("slosh_")] in "xy" else None
    last = tail.rsplit(".", 1)[-1] if tail else ""
    return _SUFFIX_DIRECTIONS.get(last)


def part_motion_name(part: str, direction: str | None) -> str:
    """Name of a mode whose kinetic energy is in ``part`` moving along ``direction``."""
    key = next((k for k in _PART_WORDS if part == k or part.startswith(k)), None)
    if key is None:
        return part if direction is None else f"{part} {direction}"
    words = _PART_WORDS[key]
    if direction in words:
        word = words[direction]
        return f"{part} {word}" if key == "beam" else word
    return part if direction is None else f"{part} {direction}"


def unique_names(names: Sequence[str]) -> tuple[str, ...]:
    """``names`` with " (2)", " (3)", ... appended to the repeats (the first keeps its name)."""
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n} ({seen[n]})")
    return tuple(out)


@dataclass(frozen=True)
class ModeNames:
    """Names of modes and where their energy is.

    Attributes
    ----------
    names : tuple of str
        Unique name of each mode.
    kinetic_part, potential_part : tuple of str
        Part holding most of the kinetic / potential energy ("" when the system has no
        per-part matrices).
    kinetic_share, potential_share : (n_modes,) float
        That part's share of its family [-].
    """

    names: tuple[str, ...]
    kinetic_part: tuple[str, ...]
    kinetic_share: np.ndarray
    potential_part: tuple[str, ...]
    potential_share: np.ndarray


@dataclass(frozen=True)
class NumberedMode:
    """One damped mode as every output of the vibration stage numbers and names it.

    Attributes
    ----------
    number : int
        1-based mode number: the order of ``modes.csv`` (damped modes by natural frequency).
    name : str
        The mode's unique name (:func:`name_modes`).
    frequency_hz : float
        Natural frequency ``|λ|/2π`` of the damped mode [Hz].
    kind : str
        ``"oscillatory"``, ``"overdamped"`` or ``"rigid body"``.
    column : int
        Column of the mode in :class:`~spreadsim.linear.modes.DampedModes` (``number - 1``).
    """

    number: int
    name: str
    frequency_hz: float
    kind: str
    column: int


def numbered_modes(damped: DampedModes, names: ModeNames | Sequence[str]) -> tuple[NumberedMode, ...]:
    """The number, name and frequency of every damped mode: the one numbering every writer uses.

    Parameters
    ----------
    damped
        The damped modes, in their order (by natural frequency).
    names
        Their names (:class:`ModeNames`, or one unique string per mode).

    Returns
    -------
    tuple of NumberedMode
        One per damped mode, numbered from 1 in the order of ``damped``.

    Raises
    ------
    ValueError
        When the names are not one unique string per mode.
    """
    given = tuple(names.names if isinstance(names, ModeNames) else names)
    if len(given) != len(damped.kinds) or len(set(given)) != len(given):
        raise ValueError(f"{len(given)} names for {len(damped.kinds)} modes, or repeated names: {given}")
    return tuple(
        NumberedMode(k + 1, given[k], float(damped.frequencies_hz[k]), damped.kinds[k], k) for k in range(len(given))
    )


#: characters a mode name keeps in a file name (space becomes "_"; the rest is %-encoded):
#: portable on Linux, macOS and Windows
_FILE_SAFE = "-.,()[]+&'=~!#$@;^{}"

#: ``mode_<number>_<frequency>Hz_<name>.vtu``
_MODE_FILE = re.compile(r"^mode_(?P<number>\d+)_(?P<frequency>[^_]+)Hz_(?P<name>.*)\.vtu$")


def mode_file_name(mode: NumberedMode, width: int = 2) -> str:
    """File name of a mode's shape: ``mode_07_8.376Hz_beams_torsion_1,_in_phase.vtu``.

    The number (zero-padded to ``width`` digits, so that the files list in mode order),
    the natural frequency to 4 significant digits and the name: spaces written as ``_``,
    ``_``, ``%`` and the characters a file name cannot hold %-encoded, so that
    :func:`read_mode_file_name` gives the name back exactly.
    """
    token = urllib.parse.quote(mode.name.replace("%", "%25").replace("_", "%5F"), safe=_FILE_SAFE + " %")
    return f"mode_{mode.number:0{width}d}_{mode.frequency_hz:.4g}Hz_{token.replace(' ', '_')}.vtu"


def read_mode_file_name(file_name: str) -> tuple[int, str, float]:
    """``(number, name, frequency [Hz])`` of a file named by :func:`mode_file_name` (the
    frequency to the 4 significant digits of the name).

    Raises
    ------
    ValueError
        When ``file_name`` is not such a name.
    """
    match = _MODE_FILE.match(file_name)
    if match is None:
        raise ValueError(f"{file_name!r} is not a mode-shape file name (mode_<number>_<frequency>Hz_<name>.vtu)")
    name = urllib.parse.unquote(match["name"].replace("_", " "))
    return int(match["number"]), name, float(match["frequency"])


def _shares(parts: Mapping[str, np.ndarray], phi: np.ndarray) -> dict[str, float]:
    energy = {p: float(np.real(np.conj(phi) @ m @ phi)) for p, m in parts.items()}
    total = sum(energy.values())
    return {p: e / total for p, e in energy.items()} if total > 0 else {p: 0.0 for p in energy}


def _direction(system: SecondOrderSystem, part_mass: np.ndarray, phi: np.ndarray) -> str | None:
    """Direction carrying most of a part's kinetic energy ``φᴴ M_p φ = Σ_i Re(φ̄_i (M_p φ)_i)``."""
    per_coordinate = np.real(np.conj(phi) * (part_mass @ phi))
    by_direction: dict[str, float] = {}
    for name, e in zip(system.coordinates, per_coordinate):
        d = coordinate_direction(name)
        if d is not None:
            by_direction[d] = by_direction.get(d, 0.0) + float(e)
    return max(by_direction, key=by_direction.__getitem__) if by_direction else None


def name_modes(
    system: SecondOrderSystem, shapes: np.ndarray, kinds: Sequence[str] | None = None, describe: Describe | None = None
) -> ModeNames:
    """Name each mode (column of ``shapes``) by the part that holds its kinetic energy.

    Parameters
    ----------
    system
        The linear model (its ``mass_parts`` and ``stiffness_parts`` give the energies).
    shapes : (n, n_modes), real or complex
        Mode shapes in the system's coordinates.
    kinds
        ``"oscillatory"``, ``"overdamped"`` or ``"rigid body"`` per mode (default all
        oscillatory); the others are named "rigid body (...)", "overdamped (...)".
    describe
        A model's own naming (see :data:`Describe`).

    Returns
    -------
    ModeNames
    """
    n_modes = shapes.shape[1]
    kinds = list(kinds) if kinds is not None else ["oscillatory"] * n_modes
    raw, kin_part, kin_share, pot_part, pot_share = [], [], np.zeros(n_modes), [], np.zeros(n_modes)
    kinetics: list[dict[str, float]] = []
    potentials: list[dict[str, float]] = []
    for k in range(n_modes):
        phi = shapes[:, k]
        kinetic = _shares(system.mass_parts, phi) if system.mass_parts else {}
        potential = _shares(system.stiffness_parts, phi) if system.stiffness_parts else {}
        kinetics.append(kinetic)
        potentials.append(potential)
        part = max(kinetic, key=kinetic.__getitem__) if kinetic else ""
        kin_part.append(part)
        kin_share[k] = kinetic.get(part, 0.0)
        stiff = max(potential, key=potential.__getitem__) if potential else ""
        pot_part.append(stiff)
        pot_share[k] = potential.get(stiff, 0.0)
        name = _rigid_translation_name(system, phi) if kinds[k] != "oscillatory" else None
        if name is None and kinetic:
            name = _pendulum_name(system, phi, kinetic, potential)
        if name is None and kinetic and describe is not None:
            name = describe(phi, kinetic, potential)
        if name is None and kinetic:
            name = part_motion_name(part, _direction(system, system.mass_parts[part], phi))
        if name is None:
            name = classify(system, phi, "oscillatory")
        if kinds[k] == "rigid body":
            name = f"rigid body ({name})"
        elif kinds[k] == "overdamped":
            name = f"overdamped ({name})"
        raw.append(name)
    return ModeNames(
        unique_names(_told_apart(raw, kinds, kinetics, potentials)),
        tuple(kin_part),
        kin_share,
        tuple(pot_part),
        pot_share,
    )


#: a mode this close (MAC) to a rigid translation of the whole machine is that travel
RIGID_TRANSLATION_MAC = 0.9

#: stiffness parts that are the pendulum's restoring mechanism (the hanging load)
PENDULUM_PARTS = ("gravity", "gravity (pendulum)", "hanger", "constraint reactions (hanging load)")

#: kinetic share of the hopper from which a mode restored by the pendulum is its sway
PENDULUM_HOPPER_SHARE = 0.2

#: name of a rigid translation of the whole machine
_TRAVEL = {"X": "trolley travel X", "Y": "cart travel Y", "Z": "machine bounce Z"}


def _rigid_translation_name(system: SecondOrderSystem, phi: np.ndarray) -> str | None:
    """ "cart travel Y" etc. for a mode that moves the whole machine as one."""
    for d, iota in system.rigid_directions.items():
        if mac_matrix(phi[:, None], np.asarray(iota, dtype=float)[:, None], system.M)[0, 0] >= RIGID_TRANSLATION_MAC:
            return _TRAVEL.get(d, f"travel {d}")
    return None


def _pendulum_name(
    system: SecondOrderSystem, phi: np.ndarray, kinetic: Mapping[str, float], potential: Mapping[str, float]
) -> str | None:
    """ "hopper sway Y" for a mode restored by the hanging load in which the hopper moves,
    even when the trolley or cart swinging against it holds more kinetic energy."""
    if not potential or "hopper" not in kinetic or kinetic["hopper"] < PENDULUM_HOPPER_SHARE:
        return None
    if max(potential, key=potential.__getitem__) not in PENDULUM_PARTS:
        return None
    return part_motion_name("hopper", _direction(system, system.mass_parts["hopper"], phi))


def _second_part(name: str, kinetic: Mapping[str, float]) -> str:
    """The part moving most besides those the name already says."""
    own = name.split(" ", 1)[0]
    rest = {p: v for p, v in kinetic.items() if not p.startswith(own.rstrip("s"))}
    return max(rest, key=rest.__getitem__) if rest else ""


def _told_apart(
    raw: list[str],
    kinds: Sequence[str],
    kinetics: Sequence[Mapping[str, float]],
    potentials: Sequence[Mapping[str, float]],
) -> list[str]:
    """Repeated names of oscillatory modes with what tells them apart: the lowest mode keeps
    the name, the others get the part holding most of their potential energy, else the
    part moving most besides the named one (if either gives every repeat its own, other
    than the name's own part)."""
    groups: dict[str, list[int]] = {}
    for k, n in enumerate(raw):
        if kinds[k] == "oscillatory":
            groups.setdefault(n, []).append(k)
    out = list(raw)
    for n, members in groups.items():
        if len(members) < 2:
            continue
        first, rest = members[0], members[1:]
        for tell, form in (
            (lambda k: max(potentials[k], key=potentials[k].__getitem__) if potentials[k] else "", "{n} [{w}]"),
            (lambda k, n=n: _second_part(n, kinetics[k]), "{n} [with {w}]"),
        ):
            words = [tell(k) for k in rest]
            if all(words) and len(set(words)) == len(words) and tell(first) not in words:
                for k, w in zip(rest, words):
                    out[k] = form.format(n=n, w=w)
                break
    return out


def match_normal_modes(
    system: SecondOrderSystem, damped: DampedModes, normal: NormalModes
) -> tuple[np.ndarray, np.ndarray]:
    """The undamped mode of the same shape as each damped mode (mass-weighted MAC, optimal
    one-to-one assignment): index per damped mode (−1 if none is left) and its MAC."""
    mac = mac_matrix(damped.shapes, normal.shapes, system.M)
    rows, cols = scipy.optimize.linear_sum_assignment(-mac)
    index = np.full(mac.shape[0], -1)
    index[rows] = cols
    value = np.array([mac[k, index[k]] if index[k] >= 0 else 0.0 for k in range(mac.shape[0])])
    return index, value


def mode_table(
    system: SecondOrderSystem, damped: DampedModes, normal: NormalModes, names: ModeNames, band_hz: float
) -> list[dict[str, Any]]:
    """One row per damped mode: number (1-based), name, kind, frequency [Hz], damping
    ratio, whether it is in the analysis band, where its energy is, and the effective
    masses [kg] along X, Y, Z of the undamped mode of the same shape."""
    index, mac = match_normal_modes(system, damped, normal)
    rows = []
    for mode in numbered_modes(damped, names):
        k = mode.column
        row: dict[str, Any] = {
            "mode": mode.number,
            "name": mode.name,
            "label": damped.labels[k],
            "kind": mode.kind,
            "frequency_hz": mode.frequency_hz,
            "damping_ratio": float(damped.damping_ratios[k]),
            "in_band": bool(damped.frequencies_hz[k] <= band_hz),
            "kinetic_energy_in": names.kinetic_part[k],
            "kinetic_share": float(names.kinetic_share[k]),
            "potential_energy_in": names.potential_part[k],
            "potential_share": float(names.potential_share[k]),
            "normal_mode": int(index[k] + 1) if index[k] >= 0 else None,
            "normal_mode_mac": float(mac[k]),
        }
        for d in ("X", "Y", "Z"):
            m = normal.effective_mass.get(d)
            row[f"effective_mass_{d}_kg"] = float(m[index[k]]) if m is not None and index[k] >= 0 else None
        rows.append(row)
    return rows


def normal_mode_names(
    damped: DampedModes, names: ModeNames, own: Sequence[str], index: np.ndarray
) -> tuple[tuple[str, ...], np.ndarray]:
    """Names of the undamped normal modes, and the damped mode each is named after.

    A normal mode with an oscillatory or rigid-body damped mode of the same shape
    (``index``, from :func:`match_normal_modes`) carries that mode's name exactly; the
    others (those whose damped modes are overdamped) keep their ``own`` name, with
    " (undamped)" (and " (2)", ...) where a damped mode has it, so that no name stands for
    two modes.

    Returns
    -------
    names : tuple of str
        One unique name per normal mode.
    mode : (n_normal,) int
        The 1-based number of the damped mode each is named after; 0 for none.
    """
    out = list(own)
    twin = np.zeros(len(own), dtype=int)
    for k, j in enumerate(index):
        if j >= 0 and damped.kinds[k] != "overdamped":
            out[j], twin[j] = names.names[k], k + 1
    taken = {out[j] for j in range(len(out)) if twin[j]} | set(names.names)
    for j in range(len(out)):
        if twin[j]:
            continue
        name = out[j] if out[j] not in taken else f"{out[j]} (undamped)"
        base, repeat = name, 1
        while name in taken:
            repeat += 1
            name = f"{base} ({repeat})"
        out[j] = name
        taken.add(name)
    return tuple(out), twin


def name_results(results: Any, describe: Describe | None = None) -> None:
    """Name the modes of a :class:`~spreadsim.vibration.analysis.VibrationResults` and add
    the table of modes: the one place that writes the modes' names into its dataset and
    summary (called again, it replaces them).

    Sets ``results.names`` (:class:`ModeNames` of the damped modes), ``results.modes``
    (:func:`numbered_modes`) and ``results.normal_names`` (:func:`normal_mode_names`),
    adds to the dataset ``mode_name`` (per ``mode``), ``normal_name`` and
    ``mode_of_normal_mode`` (per ``normal_mode``: the damped mode it is named after, 0 for
    none) and ``normal_mode_of_mode`` (per ``mode``: the undamped mode of the same shape,
    0 for none), and to the summary ``mode_names`` (oscillatory modes, as
    ``mode_labels``), the ``name`` of each entry of ``variance_share_by_mode``,
    ``non_oscillatory_modes`` and ``undamped_modes``, ``analysis_band_hz``
    (``vibration.f_max``, the FRF's upper end: modes above it are stiff contact and
    constraint modes, or beam modes no input of the analysis reaches), ``mode_table``
    (the rows of :func:`mode_table` inside the band) and ``modes_above_band`` (count,
    frequency range and number, name, frequency, where the potential energy is of each).
    """
    system, damped, normal = results.system, results.damped, results.normal
    band = float(results.summary.frequency_range_hz[1])
    names = name_modes(system, damped.shapes, damped.kinds, describe)
    modes = numbered_modes(damped, names)
    index, _ = match_normal_modes(system, damped, normal)
    own = name_modes(
        system,
        normal.shapes.astype(complex),
        ["rigid body" if f == 0 else "oscillatory" for f in normal.frequencies_hz],
        describe,
    )
    normal_names, named_after = normal_mode_names(damped, names, own.names, index)
    results.names = names
    results.modes = modes
    results.normal_names = normal_names
    ds = results.dataset
    ds["mode_name"] = (
        "mode",
        np.array([m.name for m in modes], dtype=str),
        {"long_name": "name of the complex mode from where its energy is", "units": "1"},
    )
    ds["normal_mode_of_mode"] = (
        "mode",
        np.where(index >= 0, index + 1, 0),
        {"long_name": "undamped normal mode of the same shape as the complex mode (0: none)", "units": "1"},
    )
    ds["normal_name"] = (
        "normal_mode",
        np.array(normal_names, dtype=str),
        {"long_name": "name of the undamped normal mode (that of its complex mode)", "units": "1"},
    )
    ds["mode_of_normal_mode"] = (
        "normal_mode",
        named_after,
        {"long_name": "complex mode whose name the undamped normal mode carries (0: none)", "units": "1"},
    )
    rows = mode_table(system, damped, normal, names, band)
    results.mode_rows = rows
    s = results.summary
    s.mode_names = [modes[i].name for i in damped.oscillatory]
    for entries in (s.variance_share_by_mode, s.non_oscillatory_modes, s.undamped_modes):
        for entry in entries or []:
            entry["name"] = modes[entry["mode"] - 1].name
    s.analysis_band_hz = band
    s.mode_table = [r for r in rows if r["in_band"]]
    above = [r for r in rows if not r["in_band"]]
    s.modes_above_band = {
        "count": len(above),
        "frequency_range_hz": [above[0]["frequency_hz"], above[-1]["frequency_hz"]] if above else [],
        "modes": [
            {
                "mode": r["mode"],
                "name": r["name"],
                "frequency_hz": r["frequency_hz"],
                "potential_energy_in": r["potential_energy_in"],
            }
            for r in above
        ],
    }


#: columns of ``mode_table.csv`` (unit in the name) and the row key of each
MODE_TABLE_COLUMNS = (
    ("mode", "mode"),
    ("name", "name"),
    ("label", "label"),
    ("kind", "kind"),
    ("frequency_Hz", "frequency_hz"),
    ("damping_ratio_1", "damping_ratio"),
    ("in_band", "in_band"),
    ("effective_mass_X_kg", "effective_mass_X_kg"),
    ("effective_mass_Y_kg", "effective_mass_Y_kg"),
    ("effective_mass_Z_kg", "effective_mass_Z_kg"),
    ("kinetic_energy_in", "kinetic_energy_in"),
    ("kinetic_share_1", "kinetic_share"),
    ("potential_energy_in", "potential_energy_in"),
    ("potential_share_1", "potential_share"),
    ("normal_mode", "normal_mode"),
    ("normal_mode_mac_1", "normal_mode_mac"),
)


def write_mode_table(rows: Sequence[Mapping[str, Any]], path: Any) -> Any:
    """Write the table of modes (all modes, ``in_band`` telling which are in the analysis
    band) as CSV, numbers to 15 significant digits as ``modes.csv``; returns the path."""
    import csv
    from pathlib import Path

    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([c for c, _ in MODE_TABLE_COLUMNS])
        for r in rows:
            w.writerow(
                [
                    "" if r.get(key) is None else (f"{r[key]:.15g}" if isinstance(r[key], float) else r[key])
                    for _, key in MODE_TABLE_COLUMNS
                ]
            )
    return path


def track_names(m: Any, name: str) -> list[str]:
    """Name of each track of frequency map ``m`` (``{name}_track_name`` if the map was
    named after the operating point, else the label at its first point)."""
    key = f"{name}_track_name"
    return [str(v) for v in (m[key].values if key in m else m["mode_label"].values[0])]


def map_tracks(m: Any, name: str, band_hz: float) -> dict[str, Any]:
    """Summary of frequency map ``m`` over ``name``: the tracks that enter the analysis
    band (``{name}_map_tracks``: name, frequency range [Hz], smallest step MAC) and
    their crossings and veerings (``{name}_map_events``: kind, where, the two names)."""
    import json

    f = m["natural_frequency"].values
    names = track_names(m, name)
    mac = m[f"{name}_tracking_mac"].values if f"{name}_tracking_mac" in m else np.ones_like(f)
    values = m[name].values
    shown = [j for j in range(f.shape[1]) if np.any(f[:, j] > 0) and np.min(f[:, j]) <= band_hz]
    tracks = [
        {
            "track": j + 1,
            "name": names[j],
            "range_hz": [float(f[:, j].min()), float(f[:, j].max())],
            "min_step_mac": float(mac[1:, j].min()) if f.shape[0] > 1 else 1.0,
        }
        for j in shown
    ]
    events = []
    for e in json.loads(m.attrs.get("events", "[]")):
        a, b = (t - 1 for t in e["tracks"])
        if a in shown and b in shown:
            p = e["point"]
            at = float(values[p]) if e["kind"] == "veering" else [float(values[p - 1]), float(values[p])]
            events.append({"kind": e["kind"], name: at, "modes": [names[a], names[b]]})
    return {f"{name}_map_tracks": tracks, f"{name}_map_events": events}
