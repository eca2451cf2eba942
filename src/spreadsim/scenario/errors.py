"""The error of a bad scenario input.

Owns :class:`ScenarioError`, raised by every part of :mod:`spreadsim.scenario` (and by
the commands for a bad option value) with the dotted key at fault, so that the command
line says in one line which key is wrong and what it accepts.
"""

from __future__ import annotations

__all__ = ["ScenarioError"]


class ScenarioError(ValueError):
    """Invalid scenario input; ``key`` is the dotted key at fault (or ``""``)."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)
