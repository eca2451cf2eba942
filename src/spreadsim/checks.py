"""Deprecated: the check records and verdicts are :mod:`spreadsim.verdicts` (renamed after 0.1.0).

``from spreadsim.checks import check`` still works for this release and warns.
"""

from __future__ import annotations

import warnings

from spreadsim import verdicts as _verdicts

warnings.warn(
    "spreadsim.checks is renamed spreadsim.verdicts; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)


def __getattr__(name: str) -> object:
    return getattr(_verdicts, name)
