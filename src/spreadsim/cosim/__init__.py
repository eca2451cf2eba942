"""Co-simulation master (macro-steps, data exchange, coupling error) for a multibody
subsystem and a slosh subsystem: :func:`~spreadsim.cosim.master.cosimulate`. It knows the
subsystems only by their ``init / step / outputs / rollback`` slots; the co-simulations of a
scenario are in :mod:`spreadsim.machine.routes`."""

from __future__ import annotations

from .master import CouplingLog, MultibodySlot, SloshSlot, cosimulate, hopper_frame

__all__ = ["CouplingLog", "MultibodySlot", "SloshSlot", "cosimulate", "hopper_frame"]
