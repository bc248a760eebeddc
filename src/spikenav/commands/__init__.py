"""CLI commands, one module each; see :mod:`spikenav.cli`."""
