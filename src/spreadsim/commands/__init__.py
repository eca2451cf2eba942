"""Subcommands of the ``spreadsim`` CLI.

:mod:`~spreadsim.commands.table` declares every subcommand (help, options, the function
that runs it), :mod:`~spreadsim.commands.parser` makes the parser of the table and
:mod:`~spreadsim.commands.options` holds the options and rules all commands share; each
other module holds the function of one command (``run(args) -> exit code``), imported
only when that command runs.
"""
