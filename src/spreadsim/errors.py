"""Exception types shared by all stages."""

from __future__ import annotations

from pathlib import Path

__all__ = ["SpreadsimError", "UsageError", "InputFileError", "SimulationError", "StageError", "ChecksFailed"]


class SpreadsimError(RuntimeError):
    """A run-time failure with a message meant for the user (the CLI prints it, exit 1)."""


class UsageError(SpreadsimError):
    """A command-line request that cannot be carried out as given (e.g. an ``-o`` folder
    holding files that are no spreadsim result): one line, exit code 2."""


class InputFileError(UsageError):
    """A file read as input (modal file, CFD loads table, calibrated slosh model, study
    file) that is not what its format says: one line naming the file and what is wrong,
    exit code 2. The reader of each format raises it (never a ``ValueError``, so that no
    caller mistakes a broken file for a model that merely does not apply).

    Parameters
    ----------
    path
        The file (or what it is, when the data did not come from a file).
    reason
        What is wrong, one line (line breaks are folded into spaces).
    """

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = str(path)
        self.reason = " ".join(str(reason).split())
        super().__init__(f"{self.path}: {self.reason}")


class SimulationError(SpreadsimError):
    """Time integration failed; ``t_reached`` is the last accepted time [s]."""

    def __init__(self, message: str, t_reached: float = float("nan"), status: str = "failed") -> None:
        self.t_reached = t_reached
        self.status = status
        super().__init__(message)


class StageError(SpreadsimError):
    """A stage of the chain failed; ``log_tail`` holds the last lines of its log."""

    def __init__(self, stage: str, reason: str, log_tail: str = "") -> None:
        self.stage = stage
        self.reason = reason
        self.log_tail = log_tail
        text = f"stage {stage!r} failed: {reason}"
        if log_tail:
            text += "\n--- log tail ---\n" + log_tail
        super().__init__(text)


class ChecksFailed(SpreadsimError):
    """A result failed one of its own checks (exit code 1, one line); the result is kept,
    marked failed, and ``failed`` lists the checks in words."""

    def __init__(self, message: str, failed: list[str] | None = None) -> None:
        self.failed = list(failed or [])
        super().__init__(message)
