"""Read recording: every scenario value a stage reads is recorded by its dotted key.

Owns :class:`RecordedTable`, the base of every table of the scenario's schema
(:mod:`spreadsim.scenario.schema`): while :func:`spreadsim.dependencies.recording` is
active, reading a field records its dotted key (``machine.beams.span``) with
:mod:`spreadsim.dependencies`, which makes the cache key of a stage of ``spreadsim run``
from what it read.
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, PrivateAttr

from spreadsim import dependencies

__all__ = ["RecordedTable"]


class RecordedTable(BaseModel):
    """A frozen table of the scenario that reports every value read from it.

    While :func:`spreadsim.dependencies.recording` is active, reading a field records its
    dotted key (``machine.beams.span``); :meth:`model_dump` records the whole table. A
    table learns its dotted key from the parent it is read through (the root
    :class:`Scenario` is ``""``); a table that sits at two keys (a shared default) is
    recorded as a whole at the second key, which is safe.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    #: True for the root table (:class:`~spreadsim.scenario.schema.Scenario`), whose dotted key is ``""``
    root_of_reads: ClassVar[bool] = False

    def __getattribute__(self, name: str) -> Any:
        value = object.__getattribute__(self, name)
        if dependencies._ACTIVE is None or name.startswith("_") or name not in type(self).__pydantic_fields__:
            return value
        path = _path_of(self)
        if path is None or (path == "" and name in _LABELS):  # a table built on its own; a label, no input
            return value
        key = f"{path}.{name}" if path else name
        if isinstance(value, RecordedTable):
            private = object.__getattribute__(value, "__pydantic_private__")
            known = private.get("_key")
            if known is None:
                private["_key"] = key
            elif known != key:
                dependencies.record_key(key)
        else:
            dependencies.record_key(key)
        return value

    _key: str | None = PrivateAttr(default=None)  # dotted key of this table in its scenario

    def model_dump(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        path = _path_of(self)
        if path:
            dependencies.record_key(path)
        elif path == "":
            dependencies.record_keys(set(type(self).__pydantic_fields__) - _LABELS)
        return super().model_dump(*args, **kwargs)


#: Scenario fields that label results but change none: not recorded as reads (a renamed
#: scenario reuses its results; the chain's own summary and report carry the new name).
_LABELS = frozenset({"name", "description"})


def _path_of(section: RecordedTable) -> str | None:
    if type(section).root_of_reads:
        return ""
    private = object.__getattribute__(section, "__pydantic_private__")
    return private.get("_key") if private else None
