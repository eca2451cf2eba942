"""Subcommands of the ``spreadsim`` CLI; each module provides ``register(subparsers)``."""
