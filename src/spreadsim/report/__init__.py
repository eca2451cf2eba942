"""The HTML report of ``spreadsim run`` (:func:`build_report`) and the ``equations`` stage."""

from __future__ import annotations

from .build import build_report

__all__ = ["build_report"]
