"""``spreadsim multibody``: bad input exits 2 (a bad value, a bad modal file, loads table or slosh
model: one line naming the option); a short run writes the summary with its key results."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from spreadsim import results
from spreadsim.cli import main

from .test_multibody_helpers import SMALL_BEAM, small_modal_file


def test_bad_coupling_and_bad_key_exit_2(tmp_path, capsys):
    try:
        code = main(["multibody", "paper", "-o", str(tmp_path / "a"), "--coupling", "both"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert main(["multibody", "paper", "-o", str(tmp_path / "b"), "--set", "multibody.wheelbase=-1.0"]) == 2
    assert "multibody.wheelbase" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_short_run_writes_summary_and_timeseries(tmp_path, tmp_path_factory):
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    out = tmp_path / "mb"
    sets = [*SMALL_BEAM, f'multibody.modal_file="{path}"', "simulation.t_end=1.0", "simulation.output_dt=0.02"]
    args = ["multibody", "paper", "-o", str(out), "--no-plots"]
    for item in sets:
        args += ["--set", item]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "max_beam_deflection_m",
        "max_beam_deflection_position_m",
        "max_stress_Pa",
        "max_motor_torque_Nm",
        "peak_hopper_sway_m",
        "real_time_factor",
    ):
        assert key in summary, key
    # trolley near the left support (x = 1 m) plus self-weight: the largest deflection is left of mid-span
    assert 0.0 < summary["max_beam_deflection_position_m"] < 4.0
    assert 1e-4 < summary["max_beam_deflection_m"] < 1e-2
    assert 0.0 < summary["max_stress_Pa"] < 235e6
    assert summary["max_motor_torque_Nm"]["trolley"] > 0.0
    ds = xr.open_dataset(out / "timeseries.nc", engine="h5netcdf")
    assert ds["rail_deflection"].dims == ("t", "beam", "station_x")
    assert float(ds["t"][-1]) == 1.0


def test_a_missing_artifact_file_exits_2_before_any_work(tmp_path, capsys):
    for option in ("--loads", "--modal-file", "--slosh-model"):
        assert (
            main(
                [
                    "multibody",
                    "paper",
                    "-o",
                    str(tmp_path / "c"),
                    "--coupling",
                    "oneway",
                    option,
                    str(tmp_path / "nope.csv"),
                ]
            )
            == 2
        )
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and option in err[0] and "no such file" in err[0]
        assert not (tmp_path / "c").exists()


# --------------------------------------------------------------------------- bad artifact files
@pytest.fixture(scope="module")
def good_modal(tmp_path_factory):
    """The small beam's modal file (made once per test process)."""
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    return path


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a command gets as far as opening its output folder."""

    def refuse(*args, **kwargs):
        raise AssertionError("the command started its work with a bad input file")

    monkeypatch.setattr(results, "atomic_output_dir", refuse)


def _one_clean_line(capsys, args: list[str], *fragments: str) -> str:
    """Run ``spreadsim ARGS``: exit code 2 and one line on standard error holding every fragment."""
    code = main(args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and "Traceback" not in err[0], err
    for fragment in fragments:
        assert fragment in err[0], (fragment, err[0])
    return err[0]


def _modal_data(good_modal) -> dict:
    from spreadsim.fem.modalfile import read_modal_file

    return read_modal_file(good_modal)


def _write_modal(path, data) -> None:
    """Write modal-file entries as ``write_modal_file`` does, without its checks."""
    from spreadsim.fem.modalfile import FORMAT_NAME, FORMAT_VERSION, REQUIRED

    out = {"format": np.array(FORMAT_NAME), "format_version": np.array(FORMAT_VERSION)}
    for key, value in data.items():
        out[key] = np.array(json.dumps(value)) if REQUIRED.get(key, ("",))[0] == "json" else np.asarray(value)
    np.savez_compressed(path, **out)


def _bad_modal_file(kind: str, good_modal, folder):
    path = folder / f"{kind}.npz"
    good = good_modal.read_bytes()
    if kind == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "random":
        path.write_bytes(np.random.default_rng(1).bytes(4096))
    elif kind == "folder":
        path.mkdir()
    else:
        data = _modal_data(good_modal)
        if kind == "mass_not_positive_definite":
            data["reduced_mass"] = -data["reduced_mass"]
        elif kind == "negative_frequency":
            data["frequencies_hz"] = -data["frequencies_hz"]
        elif kind == "nan_stiffness":
            data["reduced_stiffness"] = data["reduced_stiffness"].copy()
            data["reduced_stiffness"][0, 0] = np.nan
        elif kind == "pickled":
            data["part_names"] = np.array([object()], dtype=object)
        _write_modal(path, data)
    return path


MODAL_CASES = {
    "truncated": "damaged or truncated",
    "empty": "the file is empty",
    "random": "not a NumPy .npz archive",
    "folder": "is a folder",
    "mass_not_positive_definite": "reduced_mass is not positive definite",
    "negative_frequency": "frequencies_hz holds -",
    "nan_stiffness": "reduced_stiffness holds values that are not finite",
    "pickled": "holds Python objects",
}


@pytest.mark.parametrize("kind", list(MODAL_CASES))
def test_a_bad_modal_file_is_one_line_naming_the_option(kind, good_modal, tmp_path, capsys, no_work):
    path = _bad_modal_file(kind, good_modal, tmp_path)
    line = _one_clean_line(
        capsys,
        ["multibody", "paper", "-o", str(tmp_path / "out"), "--modal-file", str(path)],
        f"--modal-file {path}",
        MODAL_CASES[kind],
    )
    assert "pickle=" not in line  # no advice to load untrusted objects
    assert not (tmp_path / "out").exists()


def test_a_bad_modal_file_in_the_scenario_or_for_vibration_is_refused_the_same_way(
    good_modal, tmp_path, capsys, no_work
):
    path = _bad_modal_file("mass_not_positive_definite", good_modal, tmp_path)
    _one_clean_line(
        capsys,
        ["multibody", "paper", "-o", str(tmp_path / "a"), "--set", f"multibody.modal_file='{path}'"],
        f"multibody.modal_file {path}",
        "not positive definite",
    )
    _one_clean_line(
        capsys,
        ["vibration", "paper", "--model", "multibody", "-o", str(tmp_path / "b"), "--modal-file", str(path)],
        f"--modal-file {path}",
        "not positive definite",
    )


def test_a_modal_file_cut_anywhere_is_refused_with_the_reader_s_error(good_modal, tmp_path):
    from spreadsim.errors import InputFileError
    from spreadsim.fem.modalfile import read_modal_file

    good = good_modal.read_bytes()
    path = tmp_path / "cut.npz"
    for length in np.linspace(1, len(good) - 1, 12).astype(int):
        path.write_bytes(good[:length])
        with pytest.raises(InputFileError) as info:
            read_modal_file(path)
        assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


def test_a_modal_file_whose_support_leaves_rigid_motion_is_refused(good_modal, tmp_path):
    """Stiffness zero at the rail stations' DOFs: supported at its ends, the beam still
    moves freely there, which no beam does."""
    from spreadsim.errors import InputFileError
    from spreadsim.multibody.flexbody import load_flexible_beam

    data = _modal_data(good_modal)
    labels = [str(s) for s in data["boundary_labels"]]
    k = data["reduced_stiffness"].copy()
    free = [i for i, name in enumerate(labels) if name == "rail01.uz"]
    k[free, :] = 0.0
    k[:, free] = 0.0
    data["reduced_stiffness"] = k
    _write_modal(tmp_path / "loose.npz", data)
    with pytest.raises(InputFileError, match="still allows rigid-body motion"):
        load_flexible_beam(tmp_path / "loose.npz")


def _loads_lines(tmp_path) -> list[str]:
    from spreadsim.slosh.loads import LoadTable, write_loads

    table = LoadTable(
        t=np.array([0.01, 0.02, 0.03]),
        force=np.array([[1.0, -5.0], [2.0, -6.0], [0.0, -5.5]]),
        moment=np.array([0.5, 0.1, -0.2]),
        static=(0.0, -5.0, 0.0),
        reference_point=(0.8, 0.0),
        depth=2.4,
    )
    return write_loads(tmp_path / "good.csv", table).read_text().splitlines()


LOADS_CASES = {
    "missing_column": (lambda ls: ls[:6] + [",".join(r.split(",")[:6]) for r in ls[6:]], "missing column(s) My_dyn_Nm"),
    "no_header": (lambda ls: ls[7:], "not a 'spreadsim slosh loads v1' table"),
    "only_header": (lambda ls: ls[:7], "no data rows"),
    "text_cell": (
        lambda ls: ls[:8] + ["0.02,abc,-6,0.1,2,-1,0.1"] + ls[9:],
        "line 9, column Fx_N: 'abc' is not a number",
    ),
    "nan_cell": (lambda ls: ls[:8] + ["0.02,2,nan,0.1,2,-1,0.1"] + ls[9:], "column Fz_N: nan is not a finite number"),
    "time_not_increasing": (lambda ls: ls[:8] + ["0.01,2,-6,0.1,2,-1,0.1"] + ls[9:], "does not increase"),
    "no_depth": (lambda ls: [r for r in ls if not r.startswith("# depth_m")], "no '# depth_m:' header line"),
    "empty": (lambda ls: [], "the file is empty"),
}


@pytest.mark.parametrize("kind", list(LOADS_CASES))
def test_a_bad_loads_table_is_one_line_naming_the_option(kind, tmp_path, capsys, no_work):
    edit, fragment = LOADS_CASES[kind]
    path = tmp_path / f"{kind}.csv"
    path.write_text("\n".join(edit(_loads_lines(tmp_path))) + "\n")
    _one_clean_line(
        capsys,
        ["multibody", "paper", "-o", str(tmp_path / "out"), "--coupling", "oneway", "--loads", str(path)],
        f"--loads {path}",
        fragment,
    )
    assert not (tmp_path / "out").exists()


def test_the_good_loads_table_of_these_cases_is_read(tmp_path):
    from spreadsim.slosh.loads import read_loads

    (tmp_path / "ok.csv").write_text("\n".join(_loads_lines(tmp_path)) + "\n")
    table = read_loads(tmp_path / "ok.csv")
    assert table.t.tolist() == [0.01, 0.02, 0.03] and table.depth == 2.4 and table.static == (0.0, -5.0, 0.0)


def _slosh_model() -> dict:
    from spreadsim.slosh.calibrate import CalibratedMode, CalibratedSloshModel

    return CalibratedSloshModel(
        modes=(CalibratedMode(1, 0.62, 0.001, 0.05, 0.002, 3146.0, 0.677, 0.635),),
        width_m=1.6,
        depth_m=2.4,
        fill_height_m=0.5,
        density_kg_m3=2400.0,
        gravity_m_s2=9.81,
        loading="initial_velocity",
        acceptable=True,
    ).to_dict()


def _edited(edit):
    def text():
        d = _slosh_model()
        edit(d)
        return json.dumps(d)

    return text


SLOSH_MODEL_CASES = {
    "malformed_json": (lambda: json.dumps(_slosh_model())[:-20], "not valid JSON"),
    "missing_key": (_edited(lambda d: d["modes"][0].pop("damping_ratio")), "modes[0]: missing key 'damping_ratio'"),
    "json_list": (lambda: json.dumps([_slosh_model()]), "holds a JSON list, not an object"),
    "negative_frequency": (
        _edited(lambda d: d["modes"][0].update(frequency_hz=-0.62)),
        "modes[0].frequency_hz = -0.62 Hz: must be positive",
    ),
    "nan_frequency": (
        lambda: json.dumps(_slosh_model()).replace('"frequency_hz": 0.62', '"frequency_hz": NaN'),
        "modes[0].frequency_hz = nan: must be a finite number",
    ),
    "no_modes": (_edited(lambda d: d.update(modes=[])), "'calibrated' is true but the file holds 0 modes"),
    "negative_mass": (_edited(lambda d: d["modes"][0].update(mass_kg=-1.0)), "mass_kg = -1 kg: must not be negative"),
    "damping_beyond_the_fit": (_edited(lambda d: d["modes"][0].update(damping_ratio=-0.5)), "damping_ratio = -0.5"),
    "other_format": (_edited(lambda d: d.update(format="something else")), "not a 'spreadsim slosh model v1' model"),
}


@pytest.mark.parametrize("kind", list(SLOSH_MODEL_CASES))
def test_a_bad_slosh_model_is_one_line_naming_the_option(kind, tmp_path, capsys, no_work):
    text, fragment = SLOSH_MODEL_CASES[kind]
    path = tmp_path / f"{kind}.json"
    path.write_text(text())
    for command in (["multibody", "paper", "--coupling", "twoway"], ["vibration", "paper", "--model", "rigid5"]):
        _one_clean_line(
            capsys,
            [*command, "-o", str(tmp_path / "out"), "--slosh-model", str(path)],
            f"--slosh-model {path}",
            fragment,
        )
    assert not (tmp_path / "out").exists()
