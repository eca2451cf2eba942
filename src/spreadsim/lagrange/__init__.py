"""The Lagrange models of the paper (rigid5, flex7) as numbers: their compiled time
integration (:mod:`spreadsim.lagrange.simulation`), their linearization at an operating
point (:mod:`spreadsim.lagrange.linearize`) and the input shaper of a scenario's drive
designed on them (:mod:`spreadsim.lagrange.shaping`).

The submodules are imported on use: the time integration loads numba, the linearization sympy.
"""
