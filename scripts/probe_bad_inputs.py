"""Try every bad value of every scenario leaf (the cases of tests/test_bad_inputs.py) on
every command and print the table of docs/validation.md: tried / clean errors (exit 2,
one line naming the key, nothing written) / tracebacks / silently accepted.

Run: .venv/bin/python scripts/probe_bad_inputs.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from probe_common import call  # noqa: E402

from spreadsim import results  # noqa: E402
from spreadsim.report import run as run_with_report  # noqa: E402
from tests.test_bad_inputs import CASES, COMMANDS  # noqa: E402


class Reached(Exception):
    pass


def _refuse(*args, **kwargs):
    raise Reached


def probe() -> None:
    results.atomic_output_dir = _refuse
    run_with_report.run_chain = _refuse
    print("| command | bad inputs tried | clean errors | tracebacks | silent (work started) |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        for name, args in COMMANDS.items():
            counts = {"clean": 0, "traceback": 0, "silent": 0}
            for key, value in CASES:
                result = call([*args, "-o", str(out), "--set", f"{key}={value}"], stops=(Reached,))
                if result.stopped:
                    counts["silent"] += 1
                    continue
                lines = result.lines
                ok = (
                    not result.traceback
                    and result.code == 2
                    and len(lines) == 1
                    and key in lines[0]
                    and not out.exists()
                )
                counts["clean" if ok else "traceback"] += 1
            print(f"| {name} | {len(CASES)} | {counts['clean']} | {counts['traceback']} | {counts['silent']} |")


if __name__ == "__main__":
    probe()
