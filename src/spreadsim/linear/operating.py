"""Where a linear model was linearized: :class:`OperatingPoint`.

The quantities other code computes with are typed fields (the hopper mass, the trolley
and cart positions, the slosh modes coupled in by
:func:`spreadsim.vibration.slosh.with_slosh`); what else a model records to describe its
point (its name, the drive condition, the equilibrium coordinates, holding forces, the
multibody model's flags) stays in :attr:`OperatingPoint.description` as the model names
it. The point reads as the mapping of its JSON (:meth:`OperatingPoint.to_json`), the
``operating_point`` of ``summary.json`` and ``statespace.json``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["OperatingPoint", "SloshCoupling"]

_MASS = re.compile(r"^sloshing_mass_([a-z])_kg$")
_FREQUENCY = re.compile(r"^slosh_([a-z]\d+)_hz$")
_ARM = re.compile(r"^(.+)_arm_above_centroid_m$")


@dataclass(frozen=True)
class SloshCoupling:
    """The slosh modes a linear model carries (or why none).

    Attributes
    ----------
    modes_per_axis : slosh modes per horizontal axis (0: the concrete moves with the hopper)
    source : which slosh model supplied them (``spreadsim.vibration.slosh.SOURCE_*`` or ``"none"``)
    reason : why a given calibration was not used (None: no reason)
    sloshing_mass_kg : sloshing mass per axis (``"x"``, ``"y"``) [kg]
    frequencies_hz : each mode alone, by axis and order (``"x1"``, ``"x3"``, ...) [Hz]
    arms_m : height of each slosh coordinate's mass above the concrete's centroid (``c_n``) [m]
    """

    modes_per_axis: int
    source: str
    reason: str | None = None
    sloshing_mass_kg: Mapping[str, float] = field(default_factory=dict)
    frequencies_hz: Mapping[str, float] = field(default_factory=dict)
    arms_m: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The operating-point entries of the coupling (``slosh_modes_per_axis``, ...)."""
        return {
            "slosh_modes_per_axis": self.modes_per_axis,
            "slosh_model_source": self.source,
            "slosh_model_reason": self.reason,
            **{f"sloshing_mass_{a}_kg": m for a, m in self.sloshing_mass_kg.items()},
            **{f"slosh_{k}_hz": f for k, f in self.frequencies_hz.items()},
            **{f"{name}_arm_above_centroid_m": arm for name, arm in self.arms_m.items()},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> tuple[SloshCoupling | None, dict[str, Any]]:
        """The coupling in operating-point entries (None without ``slosh_modes_per_axis``) and the other entries."""
        rest = dict(data)
        if "slosh_modes_per_axis" not in rest:
            return None, rest
        masses, frequencies, arms = {}, {}, {}
        for key in list(rest):
            for pattern, into in ((_MASS, masses), (_FREQUENCY, frequencies), (_ARM, arms)):
                hit = pattern.match(key)
                if hit:
                    into[hit.group(1)] = rest.pop(key)
                    break
        coupling = cls(
            int(rest.pop("slosh_modes_per_axis")),
            rest.pop("slosh_model_source", "none"),
            rest.pop("slosh_model_reason", None),
            masses,
            frequencies,
            arms,
        )
        return coupling, rest


@dataclass(frozen=True, eq=False)  # compared as the mapping it reads as
class OperatingPoint(Mapping[str, Any]):
    """Where a linear model was linearized.

    Attributes
    ----------
    hopper_mass_kg : the hopper's mass in the model [kg] (None: the model does not say)
    trolley_position_m, cart_position_m : where the trolley and the cart stand [m] (None:
        the model does not say; the multibody model records its position as ``x``, ``y``
        in :attr:`description`)
    slosh : the slosh modes coupled in (None: the model was made without any asked for)
    description : everything else the model records, by its own names (``model``,
        ``drive_condition``, ``<coordinate>_eq``, ``holding_force_x_N``, ...)

    As a mapping it is :meth:`to_json` (``point["x_eq"]``, ``dict(point)``).
    """

    hopper_mass_kg: float | None = None
    trolley_position_m: float | None = None
    cart_position_m: float | None = None
    slosh: SloshCoupling | None = None
    description: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The entries of ``summary.json``'s and ``statespace.json``'s ``operating_point``."""
        typed = {
            "trolley_position_m": self.trolley_position_m,
            "cart_position_m": self.cart_position_m,
            "hopper_mass_kg": self.hopper_mass_kg,
        }
        out = {k: v for k, v in typed.items() if v is not None}
        out.update(self.description)
        if self.slosh is not None:
            out.update(self.slosh.to_json())
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> OperatingPoint:
        """The point of written entries (a file's, or a hand-built system's mapping)."""
        if isinstance(data, OperatingPoint):
            return data
        slosh, rest = SloshCoupling.from_json(data)
        return cls(
            hopper_mass_kg=rest.pop("hopper_mass_kg", None),
            trolley_position_m=rest.pop("trolley_position_m", None),
            cart_position_m=rest.pop("cart_position_m", None),
            slosh=slosh,
            description=rest,
        )

    def __getitem__(self, key: str) -> Any:
        return self.to_json()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_json())

    def __len__(self) -> int:
        return len(self.to_json())
