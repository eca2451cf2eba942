"""Linear second-order systems, neutral of any model: :class:`~spreadsim.linear.system.SecondOrderSystem`
(``M q'' + D q' + K q = B u``), its normal and damped modes (:mod:`spreadsim.linear.modes`)
and its state-space form with a file format (:mod:`spreadsim.linear.statespace`).

The Lagrange models (:mod:`spreadsim.analytic.linearize`) and the multibody model
(:mod:`spreadsim.multibody.linearize`) produce these systems; the vibration analysis
(:mod:`spreadsim.vibration`) consumes them.
"""

from .operating import OperatingPoint, SloshCoupling
from .system import SecondOrderSystem

__all__ = ["SecondOrderSystem", "OperatingPoint", "SloshCoupling"]
