"""Vibration analysis of the machine (the Adams/Vibration stage) on a linear system
(:class:`spreadsim.linear.system.SecondOrderSystem`): the analysis of a model at its
operating point (:mod:`~spreadsim.vibration.analysis`), the names of its modes by machine
part (:mod:`~spreadsim.vibration.naming`), the machine sketch of a mode
(:mod:`~spreadsim.vibration.sketch`), the slosh modes added to a system
(:mod:`~spreadsim.vibration.slosh`) and the checks against closed forms
(:mod:`~spreadsim.vibration.checks`). The model-neutral parts (FRF, PSD, modal energy,
tracking, frequency maps) are in :mod:`spreadsim.linear`."""
