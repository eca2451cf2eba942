"""No command deletes a file it did not write: ``-o`` folders holding somebody's files
are refused (exit 2, one line naming the folder and --force) before any work, results
replace only their own files, and ``spreadsim run`` keeps what it did not write."""

from __future__ import annotations

import io
import os
from pathlib import Path

import pytest

from spreadsim.chain import registry as stages_module
from spreadsim.chain.run import run_chain
from spreadsim.cli import main
from spreadsim.errors import UsageError
from spreadsim.results import atomic_output_dir
from spreadsim.scenario import load_scenario

from .test_run_chain import FAKES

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


def test_results_replace_only_their_own_files_and_force_keeps_the_rest(tmp_path):
    out = tmp_path / "r"
    with atomic_output_dir(out, "beam") as folder:
        (folder / "a.txt").write_text("1")
        (folder / "vtu").mkdir()
    (out / "mine.txt").write_text("user")
    with atomic_output_dir(out, "beam") as folder:  # a rerun: its old files go, the user's stays
        (folder / "b.txt").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == [".complete", "b.txt", "mine.txt"]
    with pytest.raises(UsageError, match="a spreadsim beam result"):  # another command's result
        with atomic_output_dir(out, "slosh"):
            pass
    with atomic_output_dir(out, "slosh", force=True) as folder:  # the beam result's files give way, the user's stays
        (folder / "c.txt").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == [".complete", "c.txt", "mine.txt"]
    with pytest.raises(RuntimeError):  # a failure leaves the folder as it was
        with atomic_output_dir(out, "slosh") as folder:
            (folder / "d.txt").write_text("4")
            raise RuntimeError("diverged")
    assert sorted(p.name for p in out.iterdir()) == [".complete", "c.txt", "mine.txt"]
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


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
