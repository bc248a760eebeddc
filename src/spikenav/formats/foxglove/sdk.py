"""foxglove-sdk, imported here only (the ``bags`` extra brings it).

The SDK is needed only when a Foxglove log is opened (``--mcap``, ``--live``), so nothing else
in spikenav imports it: :mod:`~spikenav.formats.foxglove.log` and
:mod:`~spikenav.formats.foxglove.scenes` call the functions below, which import it on first use.
Importing this module costs nothing and works without the SDK.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from spikenav.core.errors import SpikenavError

__all__ = ["channels", "foxglove", "messages"]


def foxglove() -> ModuleType:
    """The ``foxglove`` package (imported on first call).

    Raises
    ------
    SpikenavError
        If foxglove-sdk is not installed.

    Examples
    --------
    >>> from spikenav.formats.foxglove.sdk import foxglove
    >>> hasattr(foxglove(), "Context")  # doctest: +SKIP
    True
    """
    try:
        return importlib.import_module("foxglove")
    except ImportError:  # pragma: no cover - the bags extra brings it
        raise SpikenavError("--mcap and --live need foxglove-sdk (pip install spikenav[bags])") from None


def messages() -> ModuleType:
    """``foxglove.messages``, the SDK's message classes (``Timestamp``, ``SceneUpdate``, ...)."""
    foxglove()
    return importlib.import_module("foxglove.messages")


def channels() -> ModuleType:
    """``foxglove.channels``, the SDK's typed channels (``LaserScanChannel``, ...)."""
    foxglove()
    return importlib.import_module("foxglove.channels")
