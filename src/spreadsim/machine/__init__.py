"""The machine of a scenario assembled from the models: the decisions that join them.

Each model package knows its own physics only; what one model takes from another for a
scenario is decided here, once for every stage and command:

* :mod:`~spreadsim.machine.shaping`: the input shaper of each drive, designed on the
  linear rigid5 model (:mod:`spreadsim.lagrange.shaping`) with the concrete's slosh mode
  from the slosh model, handed to every model that drives the move;
* :mod:`~spreadsim.machine.models`: the models run with those shapers
  (``spreadsim.simulate``, ``simulate_batch``, ``simulate_multibody``);
* :mod:`~spreadsim.machine.slosh_case`: the CFD case of the concrete in the scenario's
  hopper, loaded by the scenario's move (``spreadsim.slosh_case``);
* :mod:`~spreadsim.machine.beams`: the multibody model's flexible cart beams from a modal file;
* :mod:`~spreadsim.machine.routes`: the co-simulations and one-way routes of the concrete's
  loads on the multibody model, their table and checks;
* :mod:`~spreadsim.machine.concrete_loads`: which one-way loads and which equivalent slosh
  model carry the concrete on the multibody model's hopper;
* :mod:`~spreadsim.machine.cross_checks`: the multibody run with rigid concrete checked
  against the Lagrange models of the same move;
* :mod:`~spreadsim.machine.vibration`: the vibration analysis of one model (linearized,
  with the concrete's slosh modes, its frequency maps over position and fill);
* :mod:`~spreadsim.machine.move_plan`: shaped moves compared on the models (``spreadsim plan``).

It sits above the model packages (:mod:`spreadsim.multibody`, :mod:`spreadsim.cosim` and
those below them) and below :mod:`spreadsim.plot` and the stage adapters
(:mod:`spreadsim.stages`), which call it. The submodules are imported on use.
"""
