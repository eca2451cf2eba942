"""The plan of a ``spreadsim run``: the stages' order, the ``--only``/``--skip`` selection,
which stages will run and what each stage does in the run.

Everything here is a pure function of its arguments: it reads no file, writes none and
prints nothing, so the rules of a run (what is reused, what is skipped and why, what is
an error) can be read and tested apart from the files they act on. What is on the disk
comes in as an argument: the ``is_cached`` predicate of :func:`stages_to_run`, the
``current`` flag of :func:`next_step`, the recorded ``timings`` of :func:`expected_times`.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass

from spreadsim.errors import SpreadsimError

from .registry import Stage

__all__ = [
    "Selection",
    "Step",
    "order_stages",
    "select_stages",
    "stages_to_run",
    "next_step",
    "expected_times",
    "timing_key",
    "DEFAULT_ESTIMATE_S",
    "USABLE",
]

#: Expected wall time [s] of a stage that has neither a recorded time nor an estimate.
DEFAULT_ESTIMATE_S = 30.0

#: The statuses of an upstream stage after which a stage that needs its result can run.
USABLE = ("ran", "cached", "kept")


def order_stages(stages: Sequence[Stage]) -> list[Stage]:
    """Stages in dependency order (declaration order where free).

    Parameters
    ----------
    stages
        The chain, in declaration order.

    Returns
    -------
    list of Stage
        Each stage after every stage of its :attr:`~spreadsim.chain.registry.Stage.upstream`.

    Raises
    ------
    SpreadsimError
        For duplicate names, an ``after``/``uses`` naming no stage, or a dependency cycle.
    """
    names = [s.name for s in stages]
    if len(set(names)) != len(names):
        raise SpreadsimError(f"duplicate stage names in the chain: {names}")
    for s in stages:
        for up in s.upstream:
            if up not in names:
                raise SpreadsimError(f"stage {s.name!r} runs after {up!r}, which is no stage ({', '.join(names)})")
    done: list[Stage] = []
    left = list(stages)
    while left:
        ready = next((s for s in left if all(u in {d.name for d in done} for u in s.upstream)), None)
        if ready is None:
            raise SpreadsimError(f"dependency cycle among stages {[s.name for s in left]}")
        done.append(ready)
        left.remove(ready)
    return done


@dataclass(frozen=True)
class Selection:
    """The stages of a run in dependency order, and which of them the user selected."""

    chain: tuple[Stage, ...]
    selected: frozenset[str]
    only: tuple[str, ...] = ()
    skip: tuple[str, ...] = ()

    @property
    def names(self) -> list[str]:
        """The stage names in dependency order."""
        return [s.name for s in self.chain]


def select_stages(stages: Sequence[Stage], only: Sequence[str] = (), skip: Sequence[str] = ()) -> Selection:
    """Order ``stages`` and apply ``--only`` and ``--skip``.

    Parameters
    ----------
    stages
        The chain, in declaration order.
    only, skip
        Stage names to run exclusively / to leave out (empty ``only``: every stage).

    Returns
    -------
    Selection
        The ordered chain and the names of the selected stages.

    Raises
    ------
    SpreadsimError
        For a name in ``only`` or ``skip`` that is no stage, and the errors of :func:`order_stages`.
    """
    chain = order_stages(stages)
    names = [s.name for s in chain]
    for n in (*only, *skip):
        if n not in names:
            raise SpreadsimError(f"unknown stage {n!r}; the stages are: {', '.join(names)}")
    selected = frozenset(n for n in names if (not only or n in only) and n not in skip)
    return Selection(tuple(chain), selected, tuple(only), tuple(skip))


def stages_to_run(selection: Selection, force: bool, is_cached: Callable[[Stage, frozenset[str]], bool]) -> list[str]:
    """The first estimate of the stages that will run, for the ``[k/n]`` count and the ETA.

    A selected stage runs if its result is not current, if ``force``, or if a stage
    upstream of it runs. It is an estimate: a stage whose upstream stage ran again may
    find the same artifacts as before and be reused after all.

    Parameters
    ----------
    selection
        The ordered and selected stages.
    force
        Re-run the selected stages even if a current result exists.
    is_cached
        Whether the result of a stage is current, given the names of the stages whose
        results will be there when it runs (the current ones and the ones that run).

    Returns
    -------
    list of str
        The names of the stages that run, in dependency order.
    """
    will_run: list[str] = []
    present: set[str] = set()
    for stage in selection.chain:
        current = is_cached(stage, frozenset(present))
        if stage.name in selection.selected and (force or not current or any(u in will_run for u in stage.upstream)):
            will_run.append(stage.name)
        if current or stage.name in will_run:
            present.add(stage.name)
    return will_run


@dataclass(frozen=True)
class Step:
    """What one stage does in a run.

    ``status`` is the status of its :class:`~spreadsim.chain.record.StageRecord` (``"kept"``,
    ``"skipped"``, ``"cached"``, ``"ran"`` for one that is to run), or ``"refused"``: it was
    named in ``--only`` but a result it needs is missing, which stops the run (``message``
    lists the missing stages with their status, ``missing`` names them).
    """

    status: str
    message: str = ""
    missing: tuple[str, ...] = ()
    #: whether the terminal is told (``"[skipped] <stage>: <message>"``): a stage left
    #: out by ``--only`` is no news, one left out for another reason is
    shown: bool = False


def next_step(
    stage: Stage, selection: Selection, force: bool, current: bool, done: Mapping[str, str], reason: str = ""
) -> Step:
    """What ``stage`` does, now that the stages before it are done.

    Parameters
    ----------
    stage
        The stage whose turn it is.
    selection
        The ordered and selected stages of the run.
    force
        Re-run the selected stages even if a current result exists.
    current
        Whether the stage's folder holds a result current with the artifacts there now.
    done
        Status of each stage before it in this run.
    reason
        Why the result in its folder is not current, when it is not (the message of a
        stage that runs).

    Returns
    -------
    Step
        Its status in the run and why.
    """
    missing = tuple(u for u in stage.after if done.get(u) not in USABLE)
    if stage.name not in selection.selected:
        why = "--skip" if stage.name in selection.skip else "not in --only"
        if current:
            return Step("kept", f"{why}; current result kept")
        return Step("skipped", why, shown=why != "not in --only")
    if missing:
        why = ", ".join(f"{u} ({done.get(u, 'not run')})" for u in missing)
        if selection.only and stage.name in selection.only:
            return Step("refused", why, missing)
        return Step("skipped", f"needs {why}", missing, shown=True)
    if current and not force:
        return Step("cached", "inputs unchanged")
    return Step("ran", "forced" if current else reason or "inputs changed or no result")


def timing_key(name: str, fast: bool) -> str:
    """The key of stage ``name``'s last wall time in ``logs/timings.json``: fast and full
    runs of a stage take very different times."""
    return f"{name}:{'fast' if fast else 'full'}"


def expected_times(
    chain: Sequence[Stage], will_run: Collection[str], timings: Mapping[str, float], fast: bool
) -> dict[str, float]:
    """Expected wall time [s] of each stage that will run, for the ETA.

    Parameters
    ----------
    chain
        The stages in dependency order.
    will_run
        Names of the stages that will run.
    timings
        The last wall time of each stage by :func:`timing_key` (earlier runs in the folder).
    fast
        Whether the run is a ``--fast`` one.

    Returns
    -------
    dict
        Stage name -> the last recorded time, else the stage's own estimate, else
        :data:`DEFAULT_ESTIMATE_S`; in the order of ``chain``.
    """
    estimates: dict[str, float] = {}
    for stage in chain:
        if stage.name in will_run:
            est = timings.get(timing_key(stage.name, fast))
            if est is None and stage.estimate_s is not None:
                est = stage.estimate_s[0 if fast else 1]
            estimates[stage.name] = est if est is not None else DEFAULT_ESTIMATE_S
    return estimates
