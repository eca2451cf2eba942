"""The records every result shares: the check record, the typed summary and the result protocol.

* :class:`Check`: one comparison of a result with a reference (made by
  :func:`spreadsim.verdicts.check`); ``to_json()`` is the record of ``summary.json``'s
  ``checks`` list, ``from_json()`` reads it back.
* :class:`Summary`: the base of the typed summary records
  (:mod:`spreadsim.summaries`: one per result type and stage). A record's fields are the
  keys of its ``summary.json`` under the same names; ``to_json()`` gives the dict that is
  written, ``from_json()`` parses one back. The keys a record does not type are kept, as
  written, in its one mapping :attr:`Summary.extra`. Every record has the keys of the
  stage protocol (``docs/run.md``): ``checks``, ``fast_changes``, ``figures``, ``inputs``,
  ``status``, ``failed_checks``, ``wall_time_s``, ``timing_s``, ``provenance``.
* :class:`Result`: what every model's result and stage result offers: ``dataset``
  (xarray), ``summary`` (a :class:`Summary`), ``checks`` (tuple of :class:`Check`),
  ``to_xarray()`` and ``write(folder)`` (its files and ``summary.json``).

How a field is written (:func:`field_spec`): a plain field always (``null`` when None); an
*optional* field only when it holds a value (its key is absent otherwise); a *flattened*
group (a :class:`Record` of keys that appear together, e.g. the 3D box's keys of a slosh
run) with its keys at the top level, all or none; a *nested* record (:func:`nested`: one,
a tuple or a dict of them) as its JSON object. A JSON value assigned to a typed field is
read into its type. A record read from JSON remembers which keys it had, so that
``from_json(d).to_json() == d`` for every ``d`` it reads (missing keys stay missing, nulls
stay null).

The summaries and check records were dicts: ``summary["key"]`` (``get``, ``[key] =
value``, ``update``) and ``check["verdict"]`` still work for one release, each with a
DeprecationWarning.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import MISSING, Field, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, runtime_checkable

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "Check",
    "CHECK_FIELDS",
    "Record",
    "Summary",
    "Result",
    "MissingFields",
    "ArtifactUse",
    "field_spec",
    "optional",
    "flattened",
    "nested",
]

R = TypeVar("R", bound="Record")

#: field metadata: written only when not None / parse from JSON / dump to JSON / a flattened group
_OPTIONAL, _PARSE, _DUMP, _GROUP, _KEY = "optional", "parse", "dump", "group", "key"


# --------------------------------------------------------------------------- checks
@dataclass(frozen=True)
class Check:
    """One check of a result against a reference (:func:`spreadsim.verdicts.check` makes it).

    Attributes
    ----------
    group : kind of reference: ``paper``, ``analytic``, ``conservation``, ``reduction``,
        ``mesh``, ``cross-check``, ``sanity``
    quantity : what is compared, in words
    value, reference : our number and the reference number (None: not available)
    unit : SI unit of both ("" dimensionless)
    reference_source : where the reference comes from
    tolerance : the deviation counted as agreement, relative or (``absolute``) in ``unit``;
        None: information only
    absolute : whether ``tolerance`` and ``deviation`` are absolute
    deviation : ``value/reference - 1`` or (``absolute``) ``value - reference``; None if a number is missing
    verdict : ``"pass"``, ``"fail"`` or ``"info"``
    note : why the tolerance, or why a number is missing
    explanation : why our number differs from the paper's ("" none)
    """

    group: str
    quantity: str
    value: float | None
    reference: float | None
    unit: str
    reference_source: str
    tolerance: float | None
    absolute: bool
    deviation: float | None
    verdict: str
    note: str = ""
    explanation: str = ""

    @property
    def failed(self) -> bool:
        """Whether the verdict is ``fail``."""
        return self.verdict == "fail"

    def to_json(self) -> dict[str, Any]:
        """The check record of ``summary.json`` (every key, in the order of the fields)."""
        return {name: getattr(self, name) for name in CHECK_FIELDS}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Check:
        """The check of a record written by :meth:`to_json` (``explanation`` may be missing;
        keys it does not know are ignored).

        Raises
        ------
        ValueError
            When a key other than ``explanation`` is missing.
        """
        missing = [k for k in CHECK_FIELDS if k not in data and k != "explanation"]
        if missing:
            raise ValueError(f"a check record without {', '.join(missing)}: {dict(data)!r:.300}")
        return cls(**{k: data[k] for k in CHECK_FIELDS if k in data})

    # the check records were dicts: read like one for a release (deprecated)
    def __getitem__(self, key: str) -> Any:
        _deprecated(f"check[{key!r}]", f"check.{key}")
        if key not in CHECK_FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def get(self, key: str, default: Any = None) -> Any:
        """Deprecated: the attribute ``key`` (``default`` if the record has none)."""
        _deprecated(f"check.get({key!r})", f"check.{key}")
        return getattr(self, key) if key in CHECK_FIELDS else default


#: The keys of a check record, in the order they are written.
CHECK_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Check))


def _deprecated(old: str, new: str) -> None:
    warnings.warn(
        f"{old}: summaries and checks are typed records now; use {new} (or .to_json() for the JSON dict)",
        DeprecationWarning,
        stacklevel=3,
    )


# --------------------------------------------------------------------------- records
def field_spec(
    *,
    default: Any = MISSING,
    default_factory: Callable[[], Any] | Any = MISSING,
    optional: bool = False,
    parse: Callable[[Any, bool], Any] | None = None,
    dump: Callable[[Any], Any] | None = None,
    key: str | None = None,
) -> Any:
    """A record field: ``optional`` ones are written only when not None; ``parse(value,
    strict)`` makes the typed value of a JSON value (not None; also applied when a JSON
    value is assigned), ``dump(value)`` the JSON value of a typed one; ``key``: the JSON
    key where it is not the field's name (a Python keyword such as ``from``)."""
    meta = {_OPTIONAL: optional, _PARSE: parse, _DUMP: dump, _KEY: key}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def optional(parse: Callable[[Any, bool], Any] | None = None, dump: Callable[[Any], Any] | None = None) -> Any:
    """A field written only when it holds a value: its key is absent from the JSON when None."""
    return field_spec(default=None, optional=True, parse=parse, dump=dump)


def flattened(group: type[Record]) -> Any:
    """A group of keys that are written together, at the top level of the record's JSON
    (the group's record, or None: none of its keys)."""
    return field(default=None, metadata={_OPTIONAL: True, _GROUP: group})


def nested(kind: type[Record] | type[Check], *, many: str = "", is_optional: bool = False) -> Any:
    """A field holding a record of ``kind`` (``many``: a ``"tuple"`` of them, a JSON list,
    or a ``"dict"`` of them by name, a JSON object); plain (always written) unless ``is_optional``."""

    def one(value: Any, strict: bool) -> Any:
        if isinstance(value, kind):
            return value
        return kind.from_json(value) if kind is Check else kind.from_json(value, strict=strict)  # type: ignore[call-arg]

    def parse(value: Any, strict: bool) -> Any:
        if many == "tuple":
            return tuple(one(v, strict) for v in value)
        if many == "dict":
            return {k: one(v, strict) for k, v in value.items()}
        return one(value, strict)

    def dump(value: Any) -> Any:
        if many == "tuple":
            return [v.to_json() for v in value]
        if many == "dict":
            return {k: v.to_json() for k, v in value.items()}
        return value.to_json()

    return field_spec(default=None, optional=is_optional, parse=parse, dump=dump)


class MissingFields(ValueError):
    """A summary read strictly lacks fields its record always has."""

    def __init__(self, record: type, missing: Iterable[str]) -> None:
        self.record = record.__name__
        self.missing = tuple(missing)
        super().__init__(f"{self.record}: summary without {', '.join(self.missing)}")


def _key(f: Field[Any]) -> str:
    """The JSON key of field ``f``."""
    return f.metadata.get(_KEY) or f.name


@dataclass(kw_only=True)
class Record:
    """Base of typed JSON records: fields named as their keys (see the module docstring).

    Attributes
    ----------
    extra : the keys of the JSON the record does not type, as written
    """

    extra: dict[str, Any] = field(default_factory=dict)
    #: keys the JSON had when the record was read (None: made in code); not compared
    _keys: frozenset[str] | None = field(default=None, repr=False, compare=False)

    def __setattr__(self, name: str, value: Any) -> None:
        # a JSON value assigned to a typed field (a nested record, checks, ...) is read into its type
        f = self.__dataclass_fields__.get(name)
        if f is not None and value is not None:
            parse, group = f.metadata.get(_PARSE), f.metadata.get(_GROUP)
            if parse is not None:  # a typed value is taken as it is
                value = parse(value, False)
            elif group is not None and not isinstance(value, Record):
                value = group.from_json(value)
        object.__setattr__(self, name, value)

    @classmethod
    def _json_fields(cls) -> tuple[Field[Any], ...]:
        return tuple(f for f in fields(cls) if f.name not in ("_keys", "extra"))

    @classmethod
    def json_keys(cls) -> tuple[str, ...]:
        """Every key the record types, those of its flattened groups included."""
        keys: list[str] = []
        for f in cls._json_fields():
            group = f.metadata.get(_GROUP)
            keys += list(group.json_keys()) if group is not None else [_key(f)]
        return tuple(keys)

    @classmethod
    def required_keys(cls) -> tuple[str, ...]:
        """The keys the record always writes (its plain fields)."""
        return tuple(_key(f) for f in cls._json_fields() if not f.metadata.get(_OPTIONAL))

    def _written(self, f: Field[Any]) -> bool:
        """Whether a field holding None is written (as null)."""
        if self._keys is not None:
            return _key(f) in self._keys
        return not f.metadata.get(_OPTIONAL)

    def to_json(self) -> dict[str, Any]:
        """The record as the JSON object of its file (values as they are: numbers, lists, dicts)."""
        out: dict[str, Any] = {}
        for f in self._json_fields():
            value = getattr(self, f.name)
            if f.metadata.get(_GROUP) is not None:
                if value is not None:
                    out.update(value.to_json())
                continue
            if value is None:
                if self._written(f):
                    out[_key(f)] = None
                continue
            dump = f.metadata.get(_DUMP)
            out[_key(f)] = dump(value) if dump is not None else value
        out.update(self.extra)
        return out

    @classmethod
    def from_json(cls: type[R], data: Mapping[str, Any], *, strict: bool = False) -> R:
        """The record of a JSON object (``to_json`` gives it back).

        Parameters
        ----------
        data
            The JSON object, e.g. a ``summary.json``.
        strict
            Refuse an object without one of the keys the record always writes
            (:meth:`required_keys`; in nested records too); else a missing key reads as None
            and stays missing in :meth:`to_json`.

        Raises
        ------
        MissingFields
            ``strict``, and a key the record always writes is missing.
        TypeError
            ``data`` is no JSON object.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"{cls.__name__}: not a JSON object: {type(data).__name__}")
        rest = dict(data)
        kwargs: dict[str, Any] = {}
        for f in cls._json_fields():
            group = f.metadata.get(_GROUP)
            if group is not None:
                keys = [k for k in group.json_keys() if k in rest]
                if keys:
                    kwargs[f.name] = group.from_json({k: rest.pop(k) for k in keys}, strict=strict)
                continue
            if _key(f) not in rest:
                kwargs[f.name] = None  # missing: None, and left out of to_json (see _written)
                continue
            value = rest.pop(_key(f))
            parse = f.metadata.get(_PARSE)
            kwargs[f.name] = parse(value, strict) if parse is not None and value is not None else value
        missing = [k for k in cls.required_keys() if k not in data]
        if strict and missing:
            raise MissingFields(cls, missing)
        return cls(**kwargs, extra=rest, _keys=frozenset(data))


@dataclass(kw_only=True)
class ArtifactUse(Record):
    """An artifact a stage consumed, as the chain records it in the summary's ``inputs``."""

    origin: str | None = field_spec(default=None, key="from")  # where it came from (``stage beam``, ``--modal-file``)
    sha256: str | None = None  # SHA-256 of its file


@dataclass(kw_only=True)
class Summary(Record):
    """Base of the typed summary records (:mod:`spreadsim.summaries`).

    Attributes
    ----------
    checks : the result's checks (:mod:`spreadsim.verdicts`); None: the result makes none
    fast_changes : ``{key: [scenario value, value used]}`` of a ``--fast`` run
    figures : the figures (``{file: caption}``, or their names)
    inputs : the artifacts a stage consumed, by name (the chain's record, :class:`ArtifactUse`)
    status, failed_checks : ``complete`` / ``failed`` and the failed checks in words (:func:`spreadsim.verdicts.mark_summary`)
    wall_time_s, timing_s : the whole wall time and its parts [s]
    provenance : who made the result from what (:func:`spreadsim.results.provenance`)
    extra : every key of the summary the record does not type, as written (a stage or
        command may add its own); the report reads none of them but the key-numbers table
    """

    checks: tuple[Check, ...] | None = nested(Check, many="tuple", is_optional=True)
    fast_changes: dict[str, list[Any]] | None = optional()
    figures: dict[str, str] | list[str] | None = optional()
    inputs: dict[str, ArtifactUse] | None = nested(ArtifactUse, many="dict", is_optional=True)
    status: str | None = optional()
    failed_checks: list[str] | None = optional()
    wall_time_s: float | None = optional()
    timing_s: dict[str, float] | None = optional()
    provenance: dict[str, Any] | None = optional()

    def add_checks(self, checks: Iterable[Check]) -> None:
        """Append ``checks`` to :attr:`checks`."""
        self.checks = (*(self.checks or ()), *checks)

    # --------------------------------------------------------------- the old dict access (deprecated)
    def _locate(self, key: str) -> tuple[Record, Field[Any]] | None:
        """The record (this one or a flattened group) and field of ``key``, or None for an untyped key."""
        for f in self._json_fields():
            group = f.metadata.get(_GROUP)
            if group is None:
                if _key(f) == key:
                    return self, f
            elif key in group.json_keys():
                inner = getattr(self, f.name)
                if inner is None:
                    return None
                return next((inner, g) for g in inner._json_fields() if _key(g) == key)
        return None

    def _item(self, key: str) -> Any:
        where = self._locate(key)
        if where is None:
            return self.extra[key]
        record, f = where
        value = getattr(record, f.name)
        if value is None and not record._written(f):
            raise KeyError(key)
        dump = f.metadata.get(_DUMP)
        return dump(value) if dump is not None and value is not None else value

    def _set(self, key: str, value: Any) -> None:
        where = self._locate(key)
        if where is None:
            self.extra[key] = value
        else:
            setattr(where[0], where[1].name, value)

    def __getitem__(self, key: str) -> Any:
        _deprecated(f"summary[{key!r}]", f"summary.{key}")
        return self._item(key)

    def get(self, key: str, default: Any = None) -> Any:
        """Deprecated: the value of ``key`` as ``summary.json`` has it (``default`` if absent)."""
        _deprecated(f"summary.get({key!r})", f"summary.{key}")
        try:
            return self._item(key)
        except KeyError:
            return default

    def __contains__(self, key: object) -> bool:
        return key in self.to_json()

    def keys(self) -> Iterator[str]:
        """Deprecated: the keys of ``summary.json``."""
        _deprecated("summary.keys()", "summary.to_json().keys()")
        return iter(self.to_json())

    def __setitem__(self, key: str, value: Any) -> None:
        _deprecated(f"summary[{key!r}] = ...", f"summary.{key} = ...")
        self._set(key, value)

    def update(self, other: Mapping[str, Any] = (), **more: Any) -> None:  # type: ignore[assignment]
        """Deprecated: set several keys (typed ones as their attributes, others in :attr:`extra`)."""
        _deprecated("summary.update(...)", "the attributes")
        for key, value in {**dict(other), **more}.items():
            self._set(key, value)


# --------------------------------------------------------------------------- the protocol
@runtime_checkable
class Result(Protocol):
    """What every result of a model or a stage offers.

    ``dataset`` its series and tables (an :class:`xarray.Dataset`, ``to_xarray()`` the same
    as written), ``summary`` its typed summary record (:class:`Summary`), ``checks`` the
    checks of that summary, ``write(folder)`` its files and ``summary.json`` (the JSON of
    ``summary``, which parses back into the same record).
    """

    @property
    def dataset(self) -> xr.Dataset: ...

    @property
    def summary(self) -> Summary: ...

    @property
    def checks(self) -> tuple[Check, ...]: ...

    def to_xarray(self) -> xr.Dataset: ...

    def write(self, folder: str | Path) -> None: ...
