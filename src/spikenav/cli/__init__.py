"""``spikenav <command>``: the command-line interface.

:mod:`.main` builds the parser and runs a command; every other module is one command and provides
``register(subparsers)``. ``python -m spikenav.cli`` runs :mod:`.__main__`. The one public name is
:func:`main`, the ``spikenav`` console script.
"""

from spikenav.cli.main import main

__all__ = ["main"]
