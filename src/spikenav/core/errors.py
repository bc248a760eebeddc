"""Typed exceptions (networkx style): callers catch these instead of checking sentinels."""


class SpikenavError(Exception):
    """Base class of every error spikenav raises on purpose (the CLI turns them into exit code 2)."""


class NoPathError(SpikenavError):
    """The goal cannot be reached from the start (no spike can ever arrive at the goal neuron)."""


class QueryError(SpikenavError, ValueError):
    """A planning query that asks nothing sensible, such as a start equal to the goal."""


class ModelFileError(SpikenavError, ValueError):
    """A model file is missing, truncated, of another format, or of an unsupported version."""


class LegacyFormatError(SpikenavError, ValueError):
    """An authors' network pickle is malformed or asks for a global outside the allow-list."""
