"""The chain of ``spreadsim run``: the stage registry, the order and plan of a run, the
per-stage cache, the progress display, and the run itself.

It sits above the stage adapters (:mod:`spreadsim.stages`), which it loads by the import
path each :class:`~spreadsim.chain.registry.Stage` names, and below the report and the CLI.
"""
