"""Self-describing data files: NetCDF (CF-1.10) and CSV with a unit in every column name.

Owns :func:`write_netcdf` (every variable with ``long_name`` and ``units``, the global
attributes ``Conventions``, ``title``, ``history``, ``source`` and the scenario's hash) and
:func:`write_csv` (every column named ``<quantity>_<unit>``, :func:`csv_column`, with a
unit of :data:`CSV_UNITS`), both written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.scenario import Scenario, scenario_hash
from spreadsim.version import __version__

from .provenance import command_line

__all__ = [
    "CF_CONVENTIONS",
    "CSV_UNITS",
    "CSV_INDEX_COLUMNS",
    "write_netcdf",
    "csv_column",
    "csv_column_unit",
    "write_csv",
]

#: The conventions every NetCDF file of spreadsim follows (global attribute ``Conventions``).
CF_CONVENTIONS = "CF-1.10"

#: Units a CSV column name may end with (``name_unit``, e.g. ``t_s``, ``natural_frequency_Hz``,
#: ``damping_ratio_1``): the CF unit without spaces and ``^`` (:func:`csv_column`); ``1`` is a
#: dimensionless quantity, as in CF.
CSV_UNITS = frozenset(
    {
        "1",
        "percent",
        "deg",
        "rad",
        "rad/s",
        "rad/s2",
        "s",
        "1/s",
        "Hz",
        "m",
        "m2",
        "m3",
        "m/s",
        "m/s2",
        "m/s3",
        "kg",
        "N",
        "N/m",
        "Nm",
        "Nm/m",
        "Ns",
        "Ns/m",
        "J",
        "W",
        "Pa",
        "Pas",
        "kg/m3",
        "m2/Hz",
        "N2/Hz",
        "kg-0.5",
        "kg0.5/s2",
    }
)

#: Columns named by what they count rather than by a quantity with a unit: the 1-based
#: mode numbers (``mode``: a complex mode of ``modes.csv``, ``normal_mode``: an undamped
#: normal mode of ``effective_mass.csv``, ``complex_mode``: there, the complex mode whose
#: name the normal mode carries). Text columns (labels, kinds, names) need no unit either.
CSV_INDEX_COLUMNS = frozenset({"mode", "normal_mode", "complex_mode"})


def _atomic_file(path: Path, write: Any) -> Path:
    """Call ``write(tmp)`` for a temporary sibling of ``path`` and rename it onto ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_netcdf(
    ds: Any,
    path: str | Path,
    *,
    command: str,
    scenario: Scenario | None = None,
    variables: Mapping[str, tuple[str, str]] | None = None,
    title: str | None = None,
    attrs: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``ds`` as a self-describing NetCDF file (CF-1.10), atomically.

    Every data variable and coordinate gets ``long_name`` and ``units`` from
    ``variables`` (``name -> (long_name, units)``) or keeps those it has; the global
    attributes are ``Conventions``, ``title``, ``history`` (time, version and command
    line that made the file), ``source``, ``spreadsim_version`` and, with a scenario,
    ``scenario_name`` and ``scenario_hash``. The caller's dataset is not changed.

    Parameters
    ----------
    ds
        The :class:`xarray.Dataset`.
    path
        The ``.nc`` file; written under a temporary name and renamed when complete.
    command
        What made the file within the command line, e.g. ``"simulate rigid5"``.
    scenario
        The scenario the data belong to (its hash and name become global attributes).
    variables
        Long names and units by variable name; dimensionless quantities and labels take ``"1"``.
    title
        The ``title`` attribute (default: the dataset's own, else ``"spreadsim <command>"``).
    attrs
        Further global attributes (e.g. ``study_hash``).

    Raises
    ------
    ValueError
        A variable without a long name or a unit (neither in ``variables`` nor on it).
    """
    path = Path(path)
    out = ds.copy(deep=False)
    table = dict(variables or {})
    unknown = sorted(set(table) - set(out.variables))
    missing = []
    for name in out.variables:
        var = out.variables[name]
        info = table.get(str(name))
        if info is not None:
            long_name, units = info
            var.attrs["long_name"], var.attrs["units"] = str(long_name), str(units)
        if not str(var.attrs.get("long_name", "")).strip() or not str(var.attrs.get("units", "")).strip():
            missing.append(str(name))
    if missing or unknown:
        raise ValueError(
            f"{path.name}: "
            + "; ".join(
                ([f"no long_name/units for {', '.join(missing)}"] if missing else [])
                + ([f"long names given for variables it does not hold: {', '.join(unknown)}"] if unknown else [])
            )
        )
    created = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    history = f"{created} spreadsim {__version__}: {command_line()} ({command})"
    if out.attrs.get("history"):
        history = f"{out.attrs['history']}\n{history}"
    out.attrs.update(dict(attrs or {}))
    out.attrs.update(
        Conventions=CF_CONVENTIONS,
        title=title or str(out.attrs.get("title") or f"spreadsim {command}"),
        history=history,
        source=f"spreadsim {__version__}",
        spreadsim_version=__version__,
    )
    if scenario is not None:
        out.attrs.update(scenario_name=scenario.name, scenario_hash=scenario_hash(scenario))
    return _atomic_file(path, lambda tmp: out.to_netcdf(tmp, engine="h5netcdf"))


def csv_column(name: str, units: str) -> str:
    """The CSV column name of quantity ``name`` in CF units ``units``: ``name_unit``, the
    unit without spaces and ``^`` (``"N m"`` -> ``Nm``, ``"m/s^2"`` -> ``m/s2``, ``"%"`` -> ``percent``).

    Raises
    ------
    ValueError
        A unit not in :data:`CSV_UNITS`.
    """
    unit = "percent" if units == "%" else units.replace(" ", "").replace("^", "")
    if unit not in CSV_UNITS:
        raise ValueError(
            f"column {name!r}: unit {units!r} is not one of the CSV units ({', '.join(sorted(CSV_UNITS))})"
        )
    return f"{name}_{unit}"


def csv_column_unit(column: str) -> str | None:
    """The unit at the end of a CSV column name (one of :data:`CSV_UNITS`), or None."""
    for unit in sorted(CSV_UNITS, key=len, reverse=True):
        if column.endswith(f"_{unit}") and len(column) > len(unit) + 1:
            return unit
    return None


def _is_text(values: np.ndarray) -> bool:
    """True for a column of labels (strings; None allowed in an object column)."""
    if values.dtype.kind in "US":
        return True
    return values.dtype.kind == "O" and all(v is None or isinstance(v, str) for v in values.ravel().tolist())


def write_csv(
    path: str | Path, columns: Mapping[str, Any], *, comments: Sequence[str] = (), fmt: str = "%.10g"
) -> Path:
    """Write a table as CSV, atomically: a header line of column names, then one line per row.

    Every column name carries its unit (``name_unit``, :func:`csv_column`), except the
    mode numbers of :data:`CSV_INDEX_COLUMNS` and text columns (labels).

    Parameters
    ----------
    path
        The ``.csv`` file.
    columns
        Column name -> values (all of one length; numbers, or text for labels).
    comments
        Lines written before the header, each prefixed ``# `` (a file format's preamble).
    fmt
        printf format of the floating-point values.

    Raises
    ------
    ValueError
        A column name without a unit, or columns of different lengths.
    """
    import csv

    names = list(columns)
    data = [np.asarray(columns[n]) for n in names]
    bad = [
        n for n, v in zip(names, data) if csv_column_unit(n) is None and n not in CSV_INDEX_COLUMNS and not _is_text(v)
    ]
    if bad:
        raise ValueError(
            f"{Path(path).name}: column(s) {', '.join(bad)} carry no unit; name them <quantity>_<unit> "
            f"with a unit of {', '.join(sorted(CSV_UNITS))} (1: dimensionless)"
        )
    lengths = {len(v) for v in data}
    if len(lengths) > 1:
        raise ValueError(f"{Path(path).name}: columns of different lengths {sorted(lengths)}")

    def cell(v: Any) -> str:
        if v is None:
            return ""
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return fmt % float(v)
        return str(v)

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            fh.write("".join(f"# {line}\n" for line in comments))
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(names)
            for row in zip(*(v.tolist() for v in data)) if data else ():
                writer.writerow([cell(v) for v in row])

    return _atomic_file(Path(path), write)
