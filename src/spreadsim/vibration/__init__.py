"""Vibration analysis (the Adams/Vibration stage): linearization, modes, FRF, PSD, energy."""

from .system import SecondOrderSystem

__all__ = ["SecondOrderSystem"]
