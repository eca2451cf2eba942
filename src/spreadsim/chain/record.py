"""The record of what happened to one stage in one ``spreadsim run``.

Owns :class:`StageRecord`: the chain (:mod:`spreadsim.chain.run`) makes one per stage and
lists them in the run's ``summary.json``; the sandbox of a stage run
(:mod:`spreadsim.chain.sandbox`) fills it in. It sits below both, so neither imports the other.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["StageRecord"]


@dataclass
class StageRecord:
    """What happened to one stage in one ``spreadsim run``.

    ``status`` is ``"ran"``, ``"cached"`` (reused), ``"kept"`` (not selected, a current
    earlier result exists), ``"skipped"``, ``"not run"``, ``"failed"``, ``"failed checks"``
    (its result, kept in its folder, fails one of its own checks: ``failed_checks``) or
    ``"interrupted"``.
    """

    name: str
    status: str
    key: str
    description: str = ""
    wall_time_s: float | None = None
    message: str = ""
    log: str | None = None
    failed_checks: list[str] = field(default_factory=list)
