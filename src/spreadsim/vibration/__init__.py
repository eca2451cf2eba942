"""Vibration analysis (the Adams/Vibration stage): linearization, modes, FRF, PSD, energy."""

from spreadsim.linear.system import SecondOrderSystem

__all__ = ["SecondOrderSystem"]
