"""Stage adapters of ``spreadsim run``: each module turns a scenario and the artifacts of
upstream stages into one domain computation and writes its files, figures and summary.

They sit above the domain packages (:mod:`spreadsim.lagrange`, :mod:`spreadsim.fem`,
:mod:`spreadsim.slosh`, :mod:`spreadsim.multibody`, :mod:`spreadsim.vibration`,
:mod:`spreadsim.cosim`), the machine of a scenario assembled from them
(:mod:`spreadsim.machine`) and :mod:`spreadsim.plot`, and below the chain
(:mod:`spreadsim.chain`), which loads them by the import path of each registered stage.
No stage imports another: what two stages share lives below them.
"""
