"""Linear second-order systems, neutral of any model: :class:`~spreadsim.linear.system.SecondOrderSystem`
(``M q'' + D q' + K q = B u``), its normal and damped modes (:mod:`spreadsim.linear.modes`)
and its state-space form with a file format (:mod:`spreadsim.linear.statespace`); what
any such system answers: frequency responses and modal contributions
(:mod:`~spreadsim.linear.frf`), output PSDs under white inputs and Welch estimates
(:mod:`~spreadsim.linear.psd`), modal energies (:mod:`~spreadsim.linear.modal_energy`),
mode tracking by MAC (:mod:`~spreadsim.linear.tracking`) and frequency maps over a
parameter (:mod:`~spreadsim.linear.frequency_map`).

The Lagrange models (:mod:`spreadsim.lagrange.linearize`) and the multibody model
(:mod:`spreadsim.multibody.linearize`) produce these systems; the machine's vibration analysis
(:mod:`spreadsim.vibration`: mode names by machine part, the machine sketch of a mode,
the checks and the slosh modes) consumes them.
"""

from .operating import OperatingPoint, SloshCoupling
from .system import SecondOrderSystem

__all__ = ["SecondOrderSystem", "OperatingPoint", "SloshCoupling"]
