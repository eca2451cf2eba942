"""Co-simulation master (macro-steps, data exchange, coupling error) for the multibody model
and a slosh subsystem: :func:`~spreadsim.cosim.master.cosimulate`."""

from __future__ import annotations

from .master import CouplingLog, cosimulate, cosimulate_paper, hopper_frame

__all__ = ["CouplingLog", "cosimulate", "cosimulate_paper", "hopper_frame"]
