"""No command deletes or overwrites a file it did not write: ``-o`` folders holding
somebody's files are refused (exit 2, one line naming the folder and --force) before any
work, results replace only their own files, ``--force`` writes beside the user's files and
never over one, another command's result is refused also with ``--force``, and
``spreadsim run`` keeps what it did not write."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import pytest

from spreadsim.chain import registry as stages_module
from spreadsim.cli import main
from spreadsim.errors import UsageError
from spreadsim.report.run import run_chain as _run_chain_with_report
from spreadsim.results import atomic_output_dir, marker_command, result_changes
from spreadsim.scenario import load_scenario

from .test_run_chain import FAKES


def run_chain(scenario, out, **options):
    """The chain without its report (``spreadsim.run_chain(..., report=False)``)."""
    return _run_chain_with_report(scenario, out, report=False, **options)


ROOT = Path(__file__).resolve().parents[1]

#: every command that writes an output folder, with the arguments of a real run
COMMANDS = {
    "simulate": ["simulate", "paper", "--model", "rigid5"],
    "beam": ["beam", "paper", "--fast"],
    "slosh": ["slosh", "paper", "--fast"],
    "slosh-dambreak": ["slosh", "--case", "dambreak", "--fast"],
    "multibody": ["multibody", "paper", "--fast"],
    "vibration": ["vibration", "paper", "--fast"],
    "study": ["study", str(ROOT / "examples" / "study_beam_section.toml")],
    "run": ["run", "paper", "--fast"],
    "plan": ["plan", "paper"],
}


def _user_files(folder: Path) -> dict[str, str]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "notes.txt").write_text("my notes\n")
    (folder / "data").mkdir(exist_ok=True)
    (folder / "data" / "measured.csv").write_text("t,a\n0,1\n")
    return {"notes.txt": "my notes\n", "data/measured.csv": "t,a\n0,1\n"}


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "run"])
def test_a_folder_of_user_files_is_refused_before_any_work(command, tmp_path, capsys):
    out = tmp_path / "project"
    kept = _user_files(out)
    code = main([*COMMANDS[command], "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and str(out) in err[0] and "--force" in err[0] and "Traceback" not in err[0]
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == sorted(kept)
    assert {name: (out / name).read_text() for name in kept} == kept
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_file_as_output_folder_is_refused(command, tmp_path, capsys):
    out = tmp_path / "results.txt"
    out.write_text("not a folder\n")
    code = main([*COMMANDS[command], "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "is a file" in err[0]
    assert out.read_text() == "not a folder\n"


def test_run_refuses_a_stage_folder_of_user_files_and_keeps_other_files(monkeypatch, tmp_path):
    monkeypatch.setattr(stages_module, "STAGES", FAKES)
    out = tmp_path / "out"
    kept = _user_files(out)
    run_chain(load_scenario(None), out, stream=io.StringIO())
    assert {name: (out / name).read_text() for name in kept} == kept
    (out / "beam" / "my_sketch.txt").write_text("beside a result: kept\n")
    run_chain(load_scenario(None, ["machine.beams.span=9.0"]), out, stream=io.StringIO())
    assert (out / "beam" / "my_sketch.txt").read_text() == "beside a result: kept\n"
    other = tmp_path / "other"
    (other / "drive").mkdir(parents=True)
    (other / "drive" / "thesis.tex").write_text("x")
    with pytest.raises(UsageError, match="drive holds files and is no spreadsim result"):
        run_chain(load_scenario(None), other, stream=io.StringIO())
    assert sorted(p.name for p in other.rglob("*")) == ["drive", "thesis.tex"]


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too) and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _fake_result(folder: Path, command: str) -> dict[str, bytes]:
    """A finished result of ``command`` in ``folder`` (the marker is what matters), as a snapshot."""
    with atomic_output_dir(folder, command) as tmp:
        (tmp / "summary.json").write_text('{"wall_time_s": 1.0}\n')
        (tmp / "timeseries.csv").write_text("t_s,x_m\n0,0\n")
        (tmp / "figures").mkdir()
        (tmp / "figures" / "sway.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    return _snapshot(folder)


def test_results_replace_only_their_own_files(tmp_path):
    out = tmp_path / "r"
    with atomic_output_dir(out, "beam") as folder:
        (folder / "a.txt").write_text("1")
        (folder / "vtu").mkdir()  # an empty folder of the result
        (folder / "modes").mkdir()
        (folder / "modes" / "mode_01.vtu").write_text("m1")
    (out / "mine.txt").write_text("user")
    (out / "modes" / "my_view.pvsm").write_text("a ParaView state of mine")  # into a folder of the result
    with atomic_output_dir(out, "beam") as folder:  # a rerun: its old files and folders go, the user's stay
        (folder / "b.txt").write_text("2")
        (folder / "modes").mkdir()
        (folder / "modes" / "mode_02.vtu").write_text("m2")
    assert sorted(_snapshot(out)) == [".complete", "b.txt", "mine.txt", "modes/mode_02.vtu", "modes/my_view.pvsm"]
    assert (out / "modes" / "my_view.pvsm").read_text() == "a ParaView state of mine" and not (out / "vtu").exists()
    assert result_changes(out) == []  # the marker records the new result's files as written
    before = _snapshot(out)
    with pytest.raises(RuntimeError):  # a failure leaves the folder as it was
        with atomic_output_dir(out, "beam") as folder:
            (folder / "d.txt").write_text("4")
            raise RuntimeError("diverged")
    assert _snapshot(out) == before
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


def test_another_commands_result_is_refused_also_with_force(tmp_path):
    out = tmp_path / "r"
    with atomic_output_dir(out, "beam") as folder:
        (folder / "beam_modal.npz").write_text("modes")
    before = _snapshot(out)
    for force in (False, True):
        with pytest.raises(UsageError, match=r"holds a spreadsim beam result, which the slosh result would overwrite"):
            with atomic_output_dir(out, "slosh", force=force):
                pytest.fail("the block runs only in an accepted folder")
    assert _snapshot(out) == before


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_refuses_another_commands_result_with_exit_2(command, tmp_path, capsys):
    """``beam -o DIR --force`` on a simulate result used to delete its timeseries; ``run
    --only equations -o DIR`` replaced its summary.json."""
    out = tmp_path / "result"
    other = "beam" if command == "simulate" else "simulate"
    before = _fake_result(out, other)
    args = ["run", "paper", "--only", "equations"] if command == "run" else COMMANDS[command]
    code = main([*args, "-o", str(out), "--force"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and f"{out} holds a spreadsim {other} result" in err[0], err
    assert "choose a new or empty folder" in err[0] and "Traceback" not in err[0]
    assert _snapshot(out) == before  # byte-identical, marker included
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]  # no lock, partial or sibling left


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "run"])
def test_force_refuses_a_users_summary_before_any_work(command, tmp_path, capsys):
    """``simulate ... -o DIR --force`` used to overwrite the user's DIR/summary.json and
    DIR/timeseries.csv."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.json").write_text('{"my": "own summary"}\n')
    (out / "timeseries.csv").write_text("t,a\n0,1\n")
    before = _snapshot(out)
    code = main([*COMMANDS[command], "-o", str(out), "--force"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert f"{out} holds summary.json, which no spreadsim" in err[0] and "--force or not" in err[0]
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


#: 2 s of simulated time, with a move that ends before them (a 0.1 m move ends at 1.5 s)
SHORT = ("--set", "simulation.t_end=2.0", "--set", "drive.x.distance=0.1")


def test_force_writes_beside_the_users_files_and_never_over_one(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "timeseries.csv").write_text("t,a\n0,1\n")  # a name the result has: found only when it is done
    (out / "notes.txt").write_text("keep me\n")
    before = _snapshot(out)
    code = main(["simulate", "paper", "-o", str(out), "--force", "--fast", "--no-plots", "-q", *SHORT])
    err = capsys.readouterr().err.strip().splitlines()
    kept = tmp_path / "mine-simulate"
    assert code == 2 and len(err) == 1, err
    assert f"{out} holds timeseries.csv, which no spreadsim simulate result wrote" in err[0]
    assert f"the finished result is in {kept} instead" in err[0]
    assert _snapshot(out) == before  # nothing in the user's folder changed
    assert marker_command(kept) == "simulate" and result_changes(kept) == []  # the work is not lost
    assert {"summary.json", "timeseries.csv", "timeseries.nc"} <= set(_snapshot(kept))
    # beside files of other names the result goes in, and a rerun replaces only its own files
    (out / "timeseries.csv").unlink()
    for _ in range(2):
        assert main(["simulate", "paper", "-o", str(out), "--force", "--fast", "--no-plots", "-q", *SHORT]) == 0
        assert (out / "notes.txt").read_text() == "keep me\n" and marker_command(out) == "simulate"
    assert sorted(_snapshot(out)) == [".complete", "notes.txt", "summary.json", "timeseries.csv", "timeseries.nc"]


def test_run_refuses_a_folder_whose_files_it_would_overwrite(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(stages_module, "STAGES", FAKES)
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.json").write_text('{"my": "own summary"}\n')
    (out / "logs").mkdir()
    (out / "logs" / "drive.log").write_text("my log\n")
    before = _snapshot(out)
    assert main(["run", "paper", "-o", str(out), "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{out} holds summary.json and logs/drive.log, which no spreadsim run wrote" in err[0]
    assert _snapshot(out) == before
    # a run's folder says so: no other command writes into it, --force or not
    run_dir = tmp_path / "run"
    run_chain(load_scenario(None), run_dir, stream=io.StringIO())
    assert marker_command(run_dir) == "run"
    before = _snapshot(run_dir)
    assert main(["simulate", "paper", "-o", str(run_dir), "--force"]) == 2
    assert f"{run_dir} holds a spreadsim run result" in capsys.readouterr().err
    assert _snapshot(run_dir) == before
    run_chain(load_scenario(None), run_dir, stream=io.StringIO())  # and the next run takes it


def test_run_takes_the_folder_of_an_older_run_without_a_marker(monkeypatch, tmp_path):
    monkeypatch.setattr(stages_module, "STAGES", FAKES)
    out = tmp_path / "out"
    run_chain(load_scenario(None), out, stream=io.StringIO())
    (out / ".complete").unlink()  # as an older spreadsim left it: known by its summary
    res = run_chain(load_scenario(None), out, stream=io.StringIO())
    assert {r.status for r in res.records} == {"cached"} and marker_command(out) == "run"


def test_study_force_refuses_a_users_file_of_a_study_name(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "results.csv").write_text("my table\n")
    (out / "notes.txt").write_text("n\n")
    before = _snapshot(out)
    assert main([*COMMANDS["study"], "-o", str(out), "--force"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{out} holds results.csv, which no spreadsim study wrote" in err[0]
    assert _snapshot(out) == before


def test_report_refuses_another_commands_result(tmp_path, capsys):
    out = tmp_path / "sim"
    before = _fake_result(out, "simulate")
    assert main(["report", str(out)]) == 2
    assert f"{out} holds a spreadsim simulate result, not the results of 'spreadsim run'" in capsys.readouterr().err
    assert _snapshot(out) == before


def test_equations_overwrites_only_its_own_output(tmp_path, capsys):
    mine = tmp_path / "mine.tex"
    mine.write_text("\\section{my notes}\n")
    assert main(["equations", "-o", str(mine)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"-o {mine}: the file exists and is no output of 'spreadsim equations'" in err[0]
    assert mine.read_text() == "\\section{my notes}\n"
    for fmt, name in (("latex", "eq.tex"), ("json", "eq.json")):  # its own earlier output is replaced
        path = tmp_path / name
        assert main(["equations", "--format", fmt, "-o", str(path)]) == 0
        assert main(["equations", "--format", fmt, "--model", "flex7", "-o", str(path)]) == 0
        assert "flex7" in path.read_text()[:200]


def test_report_writes_over_no_page_or_pdf_of_the_users(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    page, pdf = tmp_path / "page.html", tmp_path / "mine.pdf"
    page.write_text("<p>my page</p>\n")
    pdf.write_bytes(b"%PDF-1.4 mine\n")
    assert main(["report", str(out), "--html", str(page)]) == 2
    assert f"--html {page}: the file exists and is no spreadsim report" in capsys.readouterr().err
    assert main(["report", str(out), "--html", str(tmp_path / "mine.html"), "--pdf"]) == 2
    assert f"--pdf: {pdf} exists and is no spreadsim report" in capsys.readouterr().err
    assert page.read_text() == "<p>my page</p>\n" and pdf.read_bytes() == b"%PDF-1.4 mine\n"
    assert not (tmp_path / "mine.html").exists()


def test_a_result_beside_files_of_its_names_goes_into_a_new_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "modes").write_text("a file of mine where the result has a folder")
    before = _snapshot(out)
    with pytest.raises(
        UsageError,
        match=r"mine holds modes, which no spreadsim beam result wrote and the result would overwrite; it is kept",
    ):
        with atomic_output_dir(out, "beam", force=True) as folder:
            (folder / "summary.json").write_text("{}")
            (folder / "modes").mkdir()
            (folder / "modes" / "mode_01.vtu").write_text("m1")
    assert _snapshot(out) == before
    assert sorted(_snapshot(tmp_path / "mine-beam")) == [".complete", "modes/mode_01.vtu", "summary.json"]


def test_result_changes_names_each_file_and_what_happened(tmp_path, monkeypatch):
    from spreadsim.results import folders  # where result_changes reads the files

    out = tmp_path / "r"
    with atomic_output_dir(out, "beam") as folder:
        for name in ("a.txt", "b.txt", "c.txt", "d.txt"):
            (folder / name).write_text("0123456789")
    assert result_changes(out) == []
    (out / "a.txt").write_text("9876543210")
    (out / "b.txt").write_text("01234")
    (out / "c.txt").unlink()
    real = folders.file_digest

    def unreadable(path):
        if Path(path).name == "d.txt":
            raise PermissionError(13, "Permission denied")
        return real(path)

    monkeypatch.setattr(folders, "file_digest", unreadable)  # root reads any file: a refused read, made up
    assert result_changes(out) == [
        "a.txt changed since it was written (its SHA-256 differs)",
        "b.txt is shorter than when it was written (5 of 10 bytes: truncated or edited)",
        "c.txt is missing",
        "d.txt cannot be read (Permission denied)",
    ]
    assert result_changes(out, ["c.txt"]) == ["c.txt is missing"]
    (out / ".complete").write_text(json.dumps({"command": "beam", "entries": ["a.txt"]}))  # an older marker
    assert result_changes(out) is None


def test_output_into_the_current_folder_keeps_it(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    with atomic_output_dir(".", "simulate") as folder:
        (folder / "summary.json").write_text("{}")
    assert Path.cwd() == work and (work / "summary.json").is_file()
    assert os.path.samefile(os.getcwd(), work)


def test_a_second_writer_of_the_same_folder_is_refused_and_a_killed_ones_lock_is_free(tmp_path):
    import fcntl
    import subprocess
    import sys

    out = tmp_path / "o"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import fcntl, sys, time\n"
                f"h = open({str(tmp_path / '.o.lock')!r}, 'a+'); "
                "fcntl.flock(h, fcntl.LOCK_EX); h.write('spreadsim pid 1 since now'); h.flush()\n"
                "print('locked', flush=True); time.sleep(60)\n"
            ),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(UsageError, match="is being written by spreadsim pid 1"):
            with atomic_output_dir(out, "beam"):
                pass
    finally:
        holder.kill()  # like kill -9: the kernel frees the lock, the file stays
        holder.wait()
    assert (tmp_path / ".o.lock").exists()
    with atomic_output_dir(out, "beam") as folder:
        (folder / "x").write_text("")
    assert (out / "x").exists() and not (tmp_path / ".o.lock").exists()  # nothing left beside the result
    del fcntl
