"""Ctrl-C and SIGTERM during every command's work: exit 130, one line, nothing
half-written left (no partial folder, no lock, no output folder that looks finished)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: every command that writes results, with arguments that keep it busy for a while
COMMANDS = {
    "simulate": [
        "simulate",
        "paper",
        "--model",
        "flex7",
        "--set",
        "simulation.t_end=3000.0",
        "--set",
        "simulation.rtol=1e-12",
    ],
    "beam": ["beam", "paper"],
    "slosh": ["slosh", "paper", "--quiet"],
    "multibody": ["multibody", "paper", "--fast", "--set", 'multibody.beams="rigid"'],
    "vibration": ["vibration", "paper", "--model", "flex7"],
    "run": ["run", "paper", "--fast", "--only", "equations"],
    "study": ["study", str(ROOT / "examples" / "study_beam_section.toml"), "--quiet", "--workers", "1"],
}


def _busy(out: Path) -> bool:
    """The command has started writing (a partial result folder or a store exists)."""
    parent = out.parent
    return (
        any(".partial-" in p.name for p in parent.iterdir())
        or any(".partial-" in p.name for p in out.glob(".*"))
        or (out / "points").is_dir()
    )


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_interrupted_command_exits_130_and_leaves_nothing_half_written(command, sig, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "spreadsim", *COMMANDS[command], "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None and not _busy(out):
            time.sleep(0.05)
        assert proc.poll() is None, f"{command} ended before it could be interrupted: {proc.stderr.read()[-2000:]}"
        time.sleep(1.0)  # inside the work, not at its start
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-3000:]
    lines = [line for line in err.strip().splitlines() if line.startswith("spreadsim:")]
    assert lines and "interrupted" in lines[-1] and "Traceback" not in err, err[-3000:]
    left = [p.name for p in tmp_path.iterdir() if ".partial-" in p.name or p.name.endswith(".lock")]
    assert not left, left
    if command == "run":  # the chain keeps its folder, with nothing of the interrupted stage and a report that says so
        assert not [p for p in out.glob(".*") if ".partial-" in p.name]
        import json

        assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
        assert (out / "report.html").is_file()
    elif command == "study":  # finished batches stay for --resume
        assert not (out / "results.csv").exists()
    else:
        assert not out.exists()
