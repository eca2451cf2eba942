"""The calibrated equivalent slosh model as a record: ``slosh_model.json``.

Owns :class:`CalibratedMode` and :class:`CalibratedSloshModel` (what
:func:`spreadsim.slosh.calibrate.calibrate` finds on a CFD run: the regime, the modes with
CFD frequencies and damping ratios and potential-theory masses and arms, the load errors),
their JSON layout (format :data:`MODEL_FORMAT`) and the checks of a model file read back
(:meth:`CalibratedSloshModel.from_json`): one line naming the file and what is wrong.
The equivalent model (:mod:`spreadsim.slosh.equivalent`) is built from it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from spreadsim.errors import InputFileError

from .modefit import FIT_DAMPING_RANGE, ZETA_MAX

__all__ = ["MODEL_FORMAT", "CalibratedMode", "CalibratedSloshModel"]

#: ``format`` key of ``slosh_model.json``.
MODEL_FORMAT = "spreadsim slosh model v1"


@dataclass(frozen=True)
class CalibratedMode:
    """One X mode of the calibrated model: CFD frequency and damping, potential-theory mass and arm."""

    order: int  #: n = 1, 3, ...
    frequency_hz: float  #: natural frequency at the CFD's gravity (from the CFD) [Hz]
    frequency_sigma_hz: float  #: 1-sigma [Hz]
    damping_ratio: float  #: (from the CFD) [-]
    damping_ratio_sigma: float  #: 1-sigma [-]
    mass_kg: float  #: potential-theory sloshing mass, whole hopper [kg]
    arm_m: float  #: potential-theory moment arm above the floor, floor pressure included [m]
    potential_theory_hz: float  #: inviscid potential-theory frequency [Hz]
    axis: str = "x"


def _nan_to_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _nan_to_none(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nan_to_none(x) for x in v]
    return v


def _none_to_nan(v: Any) -> float:
    return float("nan") if v is None else float(v)


class _BadModel(Exception):
    """What is wrong with a slosh model's JSON (one line)."""


#: Keys every ``slosh_model.json`` has; the other keys of :meth:`CalibratedSloshModel.to_dict` may be left out.
_REQUIRED_KEYS = ("modes", "width_m", "depth_m", "fill_height_m", "density_kg_m3", "gravity_m_s2", "loading")
#: Keys every mode object has (``axis`` may be left out: ``"x"``).
_MODE_KEYS = (
    "order",
    "frequency_hz",
    "frequency_sigma_hz",
    "damping_ratio",
    "damping_ratio_sigma",
    "mass_kg",
    "arm_m",
    "potential_theory_hz",
)


def _json_kind(v: Any) -> str:
    """The JSON name of the type of ``v``."""
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    if v is None:
        return "null"
    return "object"


def _value(
    d: Mapping[str, Any],
    key: str,
    where: str,
    *,
    optional: bool = False,
    positive: bool = False,
    nonnegative: bool = False,
    unit: str = "",
) -> float:
    """``d[key]`` as a float: a finite number (``null`` is NaN when ``optional``), > 0 when
    ``positive``, >= 0 when ``nonnegative``."""
    v = d.get(key)
    name = f"{where}{key}"
    if v is None and optional:
        return float("nan")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _BadModel(f"{name} must be a number, got {json.dumps(v) if _json_kind(v) != 'object' else 'an object'}")
    if not math.isfinite(v):
        raise _BadModel(f"{name} = {v}: must be a finite number")
    u = f" {unit}" if unit else ""
    if positive and not v > 0.0:
        raise _BadModel(f"{name} = {v:g}{u}: must be positive")
    if nonnegative and v < 0.0:
        raise _BadModel(f"{name} = {v:g}{u}: must not be negative")
    return float(v)


def _mode(m: Any, k: int) -> CalibratedMode:
    """Mode ``k`` (0-based) of the ``modes`` list, checked."""
    where = f"modes[{k}]."
    if not isinstance(m, dict):
        raise _BadModel(f"modes[{k}] must be an object, got a JSON {_json_kind(m)}")
    for key in _MODE_KEYS:
        if key not in m:
            raise _BadModel(f"modes[{k}]: missing key {key!r}")
    order = m["order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise _BadModel(f"{where}order = {order!r}: must be a positive integer (1, 3, 5, ...)")
    damping = _value(m, "damping_ratio", where)
    # the oscillating fit's lower bound; the overdamped fit reaches ZETA_MAX
    z_lo, z_hi = FIT_DAMPING_RANGE[0], ZETA_MAX
    if not z_lo <= damping <= z_hi:
        raise _BadModel(
            f"{where}damping_ratio = {damping:g}: outside [{z_lo:g}, {z_hi:g}], the damping ratios a calibration "
            "gives (a negative one, a record gaining energy within the fit's uncertainty, is applied as 0)"
        )
    axis = m.get("axis", "x")
    if axis not in ("x", "y"):
        raise _BadModel(f"{where}axis {axis!r}: must be 'x' or 'y'")
    return CalibratedMode(
        order=order,
        frequency_hz=_value(m, "frequency_hz", where, positive=True, unit="Hz"),
        frequency_sigma_hz=_value(m, "frequency_sigma_hz", where, optional=True, nonnegative=True, unit="Hz"),
        damping_ratio=damping,
        damping_ratio_sigma=_value(m, "damping_ratio_sigma", where, optional=True, nonnegative=True),
        mass_kg=_value(m, "mass_kg", where, nonnegative=True, unit="kg"),
        arm_m=_value(m, "arm_m", where, unit="m"),
        potential_theory_hz=_value(m, "potential_theory_hz", where, optional=True, positive=True, unit="Hz"),
        axis=axis,
    )


def _list(d: Mapping[str, Any], key: str, kinds: Any) -> list[Any]:
    """``d[key]`` (default empty): a list of items of ``kinds``."""
    v = d.get(key, [])
    if not isinstance(v, list) or not all(isinstance(x, kinds) and not isinstance(x, bool) for x in v):
        raise _BadModel(f"{key!r} must be a list, got {json.dumps(v)[:60]}")
    return v


def _pair(d: Mapping[str, Any], key: str) -> tuple[float, float]:
    """``d[key]`` (default ``[null, null]``): two numbers or nulls, as floats (NaN for null)."""
    v = d.get(key, [None, None])
    if not isinstance(v, list) or len(v) != 2:
        raise _BadModel(f"{key!r} must be a list of two numbers, got {json.dumps(v)[:60]}")
    pair = {f"[{k}]": x for k, x in enumerate(v)}
    return (_value(pair, "[0]", key, optional=True), _value(pair, "[1]", key, optional=True))


def _source(d: Mapping[str, Any]) -> dict[str, Any]:
    """``d["source"]`` (default empty): an object."""
    v = d.get("source", {})
    if not isinstance(v, dict):
        raise _BadModel(f"'source' must be an object, got a JSON {_json_kind(v)}")
    return dict(v)


@dataclass(frozen=True)
class CalibratedSloshModel:
    """Equivalent slosh model of a hopper calibrated on one CFD run (SI units).

    ``modes`` hold the X modes with CFD frequencies and damping ratios; empty when the
    run could not be calibrated (``reason``) and when the concrete moves with the hopper
    (``regime = "rigid"``). ``fx_*`` / ``my_*`` compare the calibrated
    :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` with the CFD wall loads
    under the CFD's loading (NaN when not calibrated); ``acceptable`` is False when the
    F_x RMS error exceeds :data:`~spreadsim.slosh.calibrate.MAX_FX_RMS_REL` (``reason`` says so). A ``"rigid"``
    result is acceptable: the concrete rides with the hopper, ``regime_reason`` says why.
    """

    modes: tuple[CalibratedMode, ...]
    width_m: float  #: section width W [m]
    depth_m: float  #: hopper depth D along Y (masses are whole-hopper) [m]
    fill_height_m: float  #: mean fill depth (volume / width) [m]
    density_kg_m3: float
    gravity_m_s2: float
    loading: str  #: "initial_velocity" or "acceleration"
    signals: tuple[str, ...] = ()  #: fitted records
    window_s: tuple[float, float] = (float("nan"), float("nan"))  #: fit window [s]
    residual_rms_rel: tuple[float, ...] = ()  #: per signal
    correlation_factor: float = float("nan")  #: covariance inflation for correlated residuals
    fx_rms_rel: float = float("nan")
    fx_peak_rel: float = float("nan")
    my_rms_rel: float = float("nan")
    my_peak_rel: float = float("nan")
    compare_window_s: tuple[float, float] = (float("nan"), float("nan"))
    acceptable: bool = False
    reason: str | None = None
    source: Mapping[str, Any] = field(default_factory=dict)  #: CFD run: t_end_s, mesh_cells, wall, ...
    #: "oscillating" (damped modes), "overdamped" (one mode, zeta >= 1), "rigid" (the concrete
    #: moves with the hopper: no slosh modes) or "" (not calibrated: ``reason``)
    regime: str = ""
    regime_reason: str | None = None  #: the criterion that chose the regime, with its numbers
    #: numbers of the criteria: yield_stress_pa, wave_shear_pa, wave_amplitude_m, amplitude_ratio, zero_crossings, ...
    criterion: Mapping[str, Any] = field(default_factory=dict)

    @property
    def calibrated(self) -> bool:
        """True when the modes carry fitted frequencies and damping ratios."""
        return bool(self.modes)

    @property
    def rides_rigidly(self) -> bool:
        """True when the concrete moves with the hopper (no slosh modes, ``regime = "rigid"``)."""
        return self.regime == "rigid"

    @property
    def first_mode(self) -> CalibratedMode | None:
        return self.modes[0] if self.modes else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (NaN as null), the layout of ``slosh_model.json``."""
        d = asdict(self)
        d = {"format": MODEL_FORMAT, "calibrated": self.calibrated, **d}
        d["source"] = dict(self.source)
        d["criterion"] = dict(self.criterion)
        return _nan_to_none(d)

    def to_json(self, path: str | Path) -> Path:
        """Write ``slosh_model.json`` (format :data:`MODEL_FORMAT`)."""
        p = Path(path)
        p.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return p

    @classmethod
    def from_dict(cls, d: Any, source: str = "slosh model") -> CalibratedSloshModel:
        """The model of a ``slosh_model.json`` layout (:meth:`to_dict`), checked.

        Parameters
        ----------
        d
            The parsed JSON.
        source
            What ``d`` was read from, for the message of a bad model (the file).

        Raises
        ------
        InputFileError
            Naming ``source`` and what is wrong: not an object, another format, a missing
            key, a value that is not a finite number where one is needed, a non-positive
            frequency, width, depth, fill, density or gravity, a damping ratio outside
            :data:`FIT_DAMPING_RANGE`, a negative mass, repeated mode orders, or no modes without the
            ``reason`` that a failed calibration records.
        """
        try:
            return cls._from_checked_dict(d)
        except _BadModel as exc:
            raise InputFileError(source, str(exc)) from None

    @classmethod
    def _from_checked_dict(cls, d: Any) -> CalibratedSloshModel:
        if not isinstance(d, dict):
            raise _BadModel(f"holds a JSON {_json_kind(d)}, not an object; not a '{MODEL_FORMAT}' model")
        if d.get("format") != MODEL_FORMAT:
            raise _BadModel(f"not a '{MODEL_FORMAT}' model (format {d.get('format')!r})")
        for key in _REQUIRED_KEYS:
            if key not in d:
                raise _BadModel(f"missing key {key!r}")
        if not isinstance(d["modes"], list):
            raise _BadModel(f"'modes' must be a list of mode objects, got a JSON {_json_kind(d['modes'])}")
        modes = tuple(_mode(m, k) for k, m in enumerate(d["modes"]))
        orders = [m.order for m in modes]
        if len(set(orders)) != len(orders):
            raise _BadModel(f"modes repeat an order: {orders}")
        if "calibrated" in d and d["calibrated"] is not bool(modes):
            raise _BadModel(
                f"'calibrated' is {json.dumps(d['calibrated'])} but the file holds {len(modes)} modes"
                if isinstance(d["calibrated"], bool)
                else f"'calibrated' must be true or false, got {d['calibrated']!r}"
            )
        reason = d.get("reason")
        if reason is not None and not isinstance(reason, str):
            raise _BadModel(f"'reason' must be text or null, got {reason!r}")
        if not modes and not reason and d.get("regime") != "rigid":
            raise _BadModel("no modes, and no reason why the calibration failed: a calibrated model needs its modes")
        for key in ("width_m", "depth_m", "fill_height_m", "density_kg_m3", "gravity_m_s2"):
            _value(d, key, "", positive=True)
        if d["loading"] not in ("initial_velocity", "acceleration"):
            raise _BadModel(f"loading {d['loading']!r}: must be 'initial_velocity' or 'acceleration'")
        # the peak errors are signed (model peak above or below the CFD's); the others are not
        floats = ("correlation_factor", "fx_rms_rel", "fx_peak_rel", "my_rms_rel", "my_peak_rel")
        kw: dict[str, Any] = {
            k: _value(d, k, "", optional=True, nonnegative=not k.endswith("peak_rel")) for k in floats
        }
        for key in ("acceptable",):
            if not isinstance(d.get(key, False), bool):
                raise _BadModel(f"{key!r} must be true or false, got {d[key]!r}")
        return cls(
            modes=modes,
            width_m=_value(d, "width_m", ""),
            depth_m=_value(d, "depth_m", ""),
            fill_height_m=_value(d, "fill_height_m", ""),
            density_kg_m3=_value(d, "density_kg_m3", ""),
            gravity_m_s2=_value(d, "gravity_m_s2", ""),
            loading=str(d["loading"]),
            signals=tuple(_list(d, "signals", str)),
            window_s=_pair(d, "window_s"),
            residual_rms_rel=tuple(_none_to_nan(v) for v in _list(d, "residual_rms_rel", (int, float, type(None)))),
            compare_window_s=_pair(d, "compare_window_s"),
            acceptable=bool(d.get("acceptable", False)),
            reason=reason,
            source=_source(d),
            regime=str(d.get("regime", "oscillating" if modes else "")),
            regime_reason=d.get("regime_reason"),
            criterion=dict(d.get("criterion") or {}),
            **kw,
        )

    @classmethod
    def from_json(cls, path: str | Path) -> CalibratedSloshModel:
        """Read and check a ``slosh_model.json`` written by :meth:`to_json` (:meth:`from_dict`).

        Raises
        ------
        InputFileError
            One line naming the file and what is wrong with it (unreadable, not JSON, or
            a model :meth:`from_dict` refuses): never a silent fallback.
        """
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError:
            raise InputFileError(p, f"not text (UTF-8), so not a '{MODEL_FORMAT}' model") from None
        except OSError as exc:
            raise InputFileError(p, f"cannot read the slosh model: {exc.strerror or exc}") from None
        if not text.strip():
            raise InputFileError(p, f"the file is empty, not a '{MODEL_FORMAT}' model")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputFileError(p, f"not valid JSON: {exc}") from None
        return cls.from_dict(data, source=str(p))

    def summary(self) -> dict[str, Any]:
        """The ``calibration`` block of the slosh summary."""
        out: dict[str, Any] = {
            "calibrated": self.calibrated,
            "acceptable": self.acceptable,
            "reason": self.reason,
            "regime": self.regime,
            "regime_reason": self.regime_reason,
            "criterion": dict(self.criterion),
            "modes": [
                {
                    "order": m.order,
                    "frequency_hz": m.frequency_hz,
                    "frequency_sigma_hz": m.frequency_sigma_hz,
                    "damping_ratio": m.damping_ratio,
                    "damping_ratio_sigma": m.damping_ratio_sigma,
                    "mass_kg": m.mass_kg,
                    "arm_m": m.arm_m,
                    "potential_theory_hz": m.potential_theory_hz,
                }
                for m in self.modes
            ],
            "fx_rms_rel": self.fx_rms_rel,
            "fx_peak_rel": self.fx_peak_rel,
            "my_rms_rel": self.my_rms_rel,
            "my_peak_rel": self.my_peak_rel,
            "window_s": list(self.window_s),
            "signals": list(self.signals),
        }
        return out
