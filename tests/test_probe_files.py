"""The probe of what users hand the commands beyond scenario values (``scripts/probe_files.py``,
the table of docs/validation.md): files handed between stages, tampered caches, ``--force``
and output folders, the work guards, ``--set`` values and scenario files. Every case ends
as a clean refusal, a failed run or a right result: no traceback, no silent acceptance, no
file of the user's changed. The fast tests check that the probe tells each outcome."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

import probe_files  # noqa: E402
from probe_common import Call, FolderChange  # noqa: E402

#: Cases that do not end well yet, with their outcome (when one is fixed, take it out):
#: none.
OPEN: dict[str, str] = {}


@pytest.mark.slow
def test_every_case_is_a_clean_refusal_a_failed_run_or_a_right_result(tmp_path):
    found = probe_files.probe(tmp_path)
    print(probe_files.table(found))
    by_name = {r.case.name: r for r in found}
    assert len(by_name) == len(found), "case names are unique"
    counts = probe_files.counts(found)
    assert all(sum(by.values()) >= 8 for by in counts.values()), counts
    for name, outcome in OPEN.items():  # when one of these is fixed, take it out of OPEN
        assert by_name[name].outcome == outcome, (name, by_name[name].outcome, by_name[name].detail)
    rest = [r for r in found if r.case.name not in OPEN]
    for outcome in ("traceback", "silent", "data loss", "other"):
        assert [(r.case.name, r.detail) for r in rest if r.outcome == outcome] == [], outcome
    assert counts["caches"]["right result"] == len(
        [c for c in probe_files.cases(probe_files.Inputs(tmp_path)) if c.group == "caches"]
    ), "every tampered cache runs its stage again and says why"


# --------------------------------------------------------------------------- the probe's own sorting
def _case(**kwargs) -> probe_files.Case:
    return probe_files.Case(**{"group": "files", "name": "a case", "args": ["x"], **kwargs})


def _call(code: int | None, stderr: str = "", **kwargs) -> Call:
    return Call(("x",), code, "", stderr, **kwargs)


NOTHING = FolderChange()


@pytest.mark.parametrize(
    ("case", "result", "inputs", "change", "outcome"),
    [
        (_case(names=("--loads",)), _call(2, "spreadsim: error: --loads f: bad\n"), NOTHING, NOTHING, "clean"),
        (_case(names=("--loads",)), _call(2, "spreadsim: error: f: bad\n"), NOTHING, NOTHING, "other"),
        (_case(), _call(2, "spreadsim: error: a\nspreadsim: error: b\n"), NOTHING, NOTHING, "other"),
        (_case(), _call(2, "spreadsim: error: a\n"), NOTHING, FolderChange(new=["out"]), "other"),
        (_case(), _call(1, "spreadsim: error: integration stopped\n"), NOTHING, NOTHING, "failed run"),
        (
            _case(),
            _call(None, error="Traceback (most recent call last):\nZeroDivisionError\n"),
            NOTHING,
            NOTHING,
            "traceback",
        ),
        (_case(), _call(2, "Traceback (most recent call last):\n"), NOTHING, NOTHING, "traceback"),
        (_case(), _call(0), NOTHING, NOTHING, "silent"),
        (_case(bad=False, check=lambda d, r: None), _call(0), NOTHING, NOTHING, "right result"),
        (_case(bad=False, check=lambda d, r: "served from the cache"), _call(0), NOTHING, NOTHING, "silent"),
        (_case(), _call(2, "spreadsim: error: a\n"), FolderChange(changed=["bad/loads.csv"]), NOTHING, "data loss"),
        (_case(owned=("out",)), _call(0), NOTHING, FolderChange(changed=["out/summary.json"]), "silent"),
        (
            _case(owned=("out",), keep=("out/notes.txt",)),
            _call(0),
            NOTHING,
            FolderChange(vanished=["out/notes.txt"]),
            "data loss",
        ),
        (
            _case(bad=False, check=lambda d, r: None, stop_work=True),
            _call(None, stopped=True),
            NOTHING,
            NOTHING,
            "right result",
        ),
    ],
)
def test_the_probe_sorts_each_outcome(case, result, inputs, change, outcome, tmp_path):
    assert probe_files.classify(case, tmp_path, result, inputs, change)[0] == outcome


def test_a_failed_run_whose_result_is_not_marked_failed_is_no_failed_run(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "summary.json").write_text('{"status": "complete"}')
    result = _call(1, "spreadsim: error: a check failed\n")
    assert probe_files.classify(_case(), tmp_path, result, NOTHING, NOTHING)[0] == "other"
    (tmp_path / "out" / "summary.json").write_text('{"status": "failed"}')
    assert probe_files.classify(_case(), tmp_path, result, NOTHING, NOTHING)[0] == "failed run"


def test_a_call_reports_an_escaped_exception_and_the_parsers_exit(monkeypatch):
    from probe_common import call

    def boom(args):
        return 1 / 0

    assert call(["simulate", "--no-such-option"]).code == 2
    assert call(["--version"]).code == 0
    monkeypatch.setattr("spreadsim.commands.rheology.run", boom)
    crashed = call(["rheology", "--slump-flow", "600"])
    assert crashed.code is None and crashed.traceback and "ZeroDivisionError" in crashed.error
