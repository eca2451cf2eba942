"""The version of spreadsim, at the bottom of the package.

Owns :data:`__version__`: the installed distribution's version, or ``0.0.0+unknown`` when
running from a source tree without installation. The modules that write it into results,
cache keys and ``--version`` read it here; the root package re-exports it as
``spreadsim.__version__``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__ = version("spreadsim")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"
