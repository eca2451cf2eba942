"""Vibration analysis (the Adams/Vibration stage) of a linear system
(:class:`spreadsim.linear.system.SecondOrderSystem`): modes, FRF, PSD, random response,
modal energy, mode naming and tracking."""
