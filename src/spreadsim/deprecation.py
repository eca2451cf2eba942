"""Old names kept for one release: a renamed function under its old name warns and calls the new one."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import ParamSpec, TypeVar

__all__ = ["renamed"]

P = ParamSpec("P")
R = TypeVar("R")


def renamed(old: str, new: Callable[P, R]) -> Callable[P, R]:
    """``new`` under its old dotted name ``old``: each call warns (DeprecationWarning) and calls ``new``.

    Examples
    --------
    >>> def beam_modes(n: int) -> int:
    ...     return n
    >>> analyse_beam = renamed("spreadsim.fem.beam.analyse_beam", beam_modes)
    """
    message = f"{old} is renamed {new.__module__}.{new.__name__}; the old name goes in the next release"

    @functools.wraps(new)
    def old_name(*args: P.args, **kwargs: P.kwargs) -> R:
        warnings.warn(message, DeprecationWarning, stacklevel=2)
        return new(*args, **kwargs)

    old_name.__name__ = old.rsplit(".", 1)[-1]
    old_name.__qualname__ = old_name.__name__
    old_name.__doc__ = f"Deprecated: {message}."
    return old_name
