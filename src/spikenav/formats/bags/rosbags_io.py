"""The one place spikenav imports ``rosbags`` (the ``bags`` extra): bag readers, writers, typestores.

rosbags is optional and heavy to import (its typestores build hundreds of message classes), so
no module imports it at load time: each function here imports the part it needs when it is
called, and :mod:`spikenav.formats.bags` (reading, writing, message types) goes through them.
Without rosbags each call raises :class:`ImportError` (``exc.name == "rosbags"``) saying which
extra brings it; :func:`rosbags_available` asks without raising.

Typestores are named by :data:`STORES`: ``"ros1"`` (ROS 1 Noetic), ``"ros2"`` (rosbags'
latest ROS 2) and ``"jazzy"`` (ROS 2 Jazzy, whose type hashes the DDS link announces).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

#: Typestore names -> rosbags' ``Stores`` members.
STORES = {"ros1": "ROS1_NOETIC", "ros2": "LATEST", "jazzy": "ROS2_JAZZY"}
#: Storage plugins of a ROS 2 bag -> rosbags' ``StoragePlugin`` members.
ROS2_STORAGE = {"sqlite3": "SQLITE3", "mcap": "MCAP"}
#: The ROS 2 bag format version written (rosbag2's metadata version 9).
ROS2_BAG_VERSION = 9
INSTALL_HINT = "ROS bags need rosbags (pip install spikenav[bags])"


def rosbags_available() -> bool:
    """Whether rosbags can be imported (nothing is imported to find out)."""
    return importlib.util.find_spec("rosbags") is not None


def _rosbags(module: str) -> Any:
    try:
        return importlib.import_module(f"rosbags.{module}")
    except ImportError as exc:
        if exc.name is not None and exc.name.split(".")[0] != "rosbags":
            raise  # one of rosbags' own dependencies: its message says which
        raise ImportError(f"{INSTALL_HINT}: {exc}", name="rosbags") from exc


def typestore(store: str, message_definitions: dict[str, str]) -> Any:
    """A typestore (:data:`STORES`) with the given ``.msg`` definitions (``pkg/msg/Type -> text``) registered."""
    typesys = _rosbags("typesys")
    ts = typesys.get_typestore(getattr(typesys.Stores, STORES[store]))
    types: dict = {}
    for name, text in message_definitions.items():
        types.update(typesys.get_types_from_msg(text, name))
    ts.register(types)
    return ts


def open_reader(path: Path, default_typestore: Any) -> Any:
    """An opened ``AnyReader`` of one bag (ROS 1 file or ROS 2 folder); its errors are rosbags' own."""
    reader = _rosbags("highlevel").AnyReader([path], default_typestore=default_typestore)
    reader.open()
    return reader


def bag_writer(path: str | Path, fmt: str) -> Any:
    """An unopened rosbags writer of ``fmt`` (``ros1``, or a ROS 2 storage of :data:`ROS2_STORAGE`)."""
    if fmt == "ros1":
        return _rosbags("rosbag1").Writer(path)
    rosbag2 = _rosbags("rosbag2")
    plugin = getattr(rosbag2.StoragePlugin, ROS2_STORAGE[fmt])
    return rosbag2.Writer(path, version=ROS2_BAG_VERSION, storage_plugin=plugin)
