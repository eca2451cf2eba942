"""Every file of a chain run describes itself: CF-1.10 NetCDF (long name and unit of every
variable and coordinate, Conventions, history, version, scenario hash), a unit in every
CSV column name, 1-based mode numbers, and one wall time per summary. Checked on the
session's ``spreadsim run paper --fast`` (the fixture the end-to-end test shares)."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from spreadsim import __version__
from spreadsim.results import CSV_INDEX_COLUMNS, CSV_UNITS, csv_column, write_csv, write_netcdf

#: a column name ``<quantity>_<unit>`` with one of the CSV units
UNIT_SUFFIX = re.compile(r"^.+_(" + "|".join(re.escape(u) for u in sorted(CSV_UNITS, key=len, reverse=True)) + r")$")

#: wall-time keys that the one ``wall_time_s`` (and its parts in ``timing_s``) replaced
OLD_WALL_KEYS = {
    "stage_wall_time_s",
    "solver_wall_time_s",
    "total_wall_time_s",
    "analysis_wall_time_s",
    "derive_time_s",
    "render_time_s",
    "output_time_s",
    "python_time_s",
}

#: keys of a summary that hold other summaries (each checked in its own file) or run records
EMBEDDED = {"stages", "run", "models"}


@pytest.fixture(scope="module")
def out(fast_chain) -> Path:
    assert fast_chain.returncode == 0, fast_chain.stderr[-3000:]
    return fast_chain.out


def _files(out: Path, pattern: str) -> list[Path]:
    return sorted(
        p for p in out.rglob(pattern) if "/case/" not in str(p) and not any(part.startswith(".") for part in p.parts)
    )


@pytest.mark.heavy
def test_every_netcdf_file_follows_cf_1_10(out):
    files = _files(out, "*.nc")
    assert {
        "simulate_rigid5/timeseries.nc",
        "simulate_flex7/timeseries.nc",
        "slosh/slosh.nc",
        "multibody/timeseries.nc",
        "multibody/oneway/timeseries.nc",
        "multibody/rigid/timeseries.nc",
        "vibration/flex7/vibration.nc",
    } <= {str(p.relative_to(out)) for p in files}
    for path in files:
        name = path.relative_to(out)
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            for var, item in ds.variables.items():
                for attr in ("long_name", "units"):
                    value = item.attrs.get(attr)
                    assert isinstance(value, str) and value.strip(), f"{name}: {var} has no {attr}"
            attrs = ds.attrs
            assert str(attrs.get("Conventions", "")).startswith("CF-1.10"), name
            assert "spreadsim" in str(attrs.get("history", "")) and "spreadsim run paper" in attrs["history"], name
            assert attrs.get("spreadsim_version") == __version__, name
            summary = json.loads((path.parent / "summary.json").read_text())
            assert attrs.get("scenario_hash") and attrs["scenario_hash"] == summary["provenance"]["scenario_hash"], name
            assert attrs.get("title"), name


def _csv_header_and_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], rows[1:]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@pytest.mark.heavy
def test_every_csv_column_name_carries_its_unit(out):
    files = _files(out, "*.csv")
    assert {
        "simulate_rigid5/timeseries.csv",
        "slosh/loads.csv",
        "slosh/surface.csv",
        "vibration/flex7/modes.csv",
        "vibration/flex7/effective_mass.csv",
    } <= {str(p.relative_to(out)) for p in files}
    for path in files:
        header, rows = _csv_header_and_rows(path)
        assert rows, path
        for j, column in enumerate(header):
            if UNIT_SUFFIX.match(column) or column in CSV_INDEX_COLUMNS:
                continue
            values = [row[j] for row in rows if row[j]]
            assert values and not any(_is_number(v) for v in values), (
                f"{path.relative_to(out)}: column {column!r} carries no unit"
            )


@pytest.mark.heavy
def test_mode_numbers_are_one_based_and_named_for_what_they_count(out):
    for model in ("rigid5", "flex7", "multibody"):
        folder = out / "vibration" / model
        header, rows = _csv_header_and_rows(folder / "modes.csv")
        assert header[0] == "mode" and [int(r[0]) for r in rows] == list(range(1, len(rows) + 1))
        header, rows = _csv_header_and_rows(folder / "effective_mass.csv")
        assert header[0] == "normal_mode" and "mode" not in header
        assert [int(r[0]) for r in rows] == list(range(1, len(rows) + 1))
        header, rows = _csv_header_and_rows(folder / "modal_energy.csv")
        assert header[0] == "mode" and min(int(r[0]) for r in rows) == 1
        with xr.open_dataset(folder / "vibration.nc", engine="h5netcdf") as ds:
            for dim in ("mode", "normal_mode", "map_mode"):
                if dim in ds.coords:
                    assert list(ds[dim].values) == list(range(1, ds.sizes[dim] + 1)), (model, dim)


def _keys(doc: Any, path: str = "") -> list[str]:
    if isinstance(doc, dict):
        out = []
        for key, value in doc.items():
            if key in EMBEDDED or key == "timing_s":
                continue
            out.append(f"{path}{key}")
            out.extend(_keys(value, f"{path}{key}."))
        return out
    if isinstance(doc, list):
        return [k for v in doc for k in _keys(v, path)]
    return []


@pytest.mark.heavy
def test_every_summary_has_one_wall_time(out):
    summaries = _files(out, "summary.json")
    assert len(summaries) >= 10
    for path in summaries:
        doc = json.loads(path.read_text())
        assert isinstance(doc.get("wall_time_s"), float) and doc["wall_time_s"] > 0, path.relative_to(out)
        others = [
            k
            for k in _keys(doc)
            if k != "wall_time_s" and ("wall_time" in k.rsplit(".", 1)[-1] or k.rsplit(".", 1)[-1] in OLD_WALL_KEYS)
        ]
        assert not others, f"{path.relative_to(out)}: more wall-time keys {others}"
        timing = doc.get("timing_s", {})
        assert isinstance(timing, dict) and all(v is None or isinstance(v, float) for v in timing.values()), path


def test_the_writers_refuse_what_does_not_describe_itself(tmp_path):
    ds = xr.Dataset(
        {"sway": ("t", np.zeros(3), {"units": "rad"})},
        coords={"t": ("t", np.arange(3.0), {"units": "s", "long_name": "time"})},
    )
    with pytest.raises(ValueError, match="sway"):
        write_netcdf(ds, tmp_path / "a.nc", command="test")
    assert not list(tmp_path.iterdir())  # nothing half-written
    path = write_netcdf(ds, tmp_path / "a.nc", command="test", variables={"sway": ("sway angle", "rad")})
    with xr.open_dataset(path, engine="h5netcdf") as back:
        assert (
            back["sway"].attrs == {"units": "rad", "long_name": "sway angle"} and back.attrs["Conventions"] == "CF-1.10"
        )
    assert "long_name" not in ds["sway"].attrs  # the caller's dataset is unchanged
    with pytest.raises(ValueError, match=r"column\(s\) t carry no unit"):
        write_csv(tmp_path / "a.csv", {"t": [0.0, 1.0]})
    write_csv(
        tmp_path / "a.csv", {csv_column("t", "s"): [0.0, 1.0], csv_column("a", "m/s^2"): [1, 2], "label": ["x", "y"]}
    )
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == "t_s,a_m/s2,label"
