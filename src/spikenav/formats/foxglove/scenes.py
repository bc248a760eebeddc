"""The Foxglove messages :class:`~spikenav.formats.foxglove.log.FoxgloveLog` logs, built from arrays.

Each function returns one ``foxglove.messages`` object (or two, for a robot pose and its
transform); none of them logs anything. foxglove-sdk is imported when a message is built
(:mod:`~spikenav.formats.foxglove.sdk`), so importing this module does not need it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from spikenav.formats.foxglove.sdk import messages

#: Line segments of the cost layers are drawn short of the waypoint spheres by this part of an edge.
EDGE_INSET = 0.1


def timestamp(t_ns: int) -> Any:
    """A ``foxglove.messages.Timestamp`` of a log time in nanoseconds."""
    fm = messages()

    return fm.Timestamp(int(t_ns // 1_000_000_000), int(t_ns % 1_000_000_000))


def quaternion(yaw: float = 0.0) -> Any:
    """The rotation by ``yaw`` radians about z."""
    fm = messages()

    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def pose(x: float, y: float, yaw: float = 0.0) -> Any:
    """A ``Pose`` on the ground plane."""
    fm = messages()

    return fm.Pose(position=fm.Vector3(x=float(x), y=float(y), z=0.0), orientation=quaternion(yaw))


def _labelled_spheres(xy, size: float, colors: list, labels: list[str], font_size: float) -> tuple[list, list]:
    """A sphere and a label at each point (the waypoints, the neurons that fired)."""
    fm = messages()

    spheres, texts = [], []
    for (x, y), color, label in zip(xy, colors, labels):
        spheres.append(fm.SpherePrimitive(pose=pose(x, y), size=fm.Vector3(x=size, y=size, z=size), color=color))
        texts.append(
            fm.TextPrimitive(
                pose=pose(x, y),
                billboard=True,
                font_size=font_size,
                scale_invariant=True,
                color=fm.Color(r=1, g=1, b=1, a=1),
                text=label,
            )
        )
    return spheres, texts


def waypoint_scene(xy: np.ndarray, labels: list[str], t_ns: int) -> Any:
    """One blue sphere per waypoint, each with its label."""
    fm = messages()

    colors = [fm.Color(r=0.2, g=0.5, b=1.0, a=0.8)] * len(xy)
    spheres, texts = _labelled_spheres(xy, 0.6, colors, labels, 12.0)
    ent = fm.SceneEntity(timestamp=timestamp(t_ns), frame_id="map", id="waypoints", spheres=spheres, texts=texts)
    return fm.SceneUpdate(entities=[ent])


def spike_wave_scene(xy: np.ndarray, first_spike: np.ndarray, t_ns: int) -> Any:
    """A sphere per neuron that fired, early spikes red and late ones blue, labelled by its first-spike time."""
    fm = messages()

    fs = np.asarray(first_spike)
    fired = np.flatnonzero(fs >= 0)
    top = max(int(fs.max(initial=0)), 1)
    colors = [fm.Color(r=1.0 - float(fs[i]) / top, g=0.2, b=float(fs[i]) / top, a=0.7) for i in fired]
    spheres, texts = _labelled_spheres(xy[fired], 1.0, colors, [str(int(fs[i])) for i in fired], 11.0)
    ent = fm.SceneEntity(timestamp=timestamp(t_ns), frame_id="map", id="spike_wave", spheres=spheres, texts=texts)
    return fm.SceneUpdate(entities=[ent])


def path_poses(xy: np.ndarray, t_ns: int) -> Any:
    """A path through the points ``xy`` in frame ``map``."""
    fm = messages()

    return fm.PosesInFrame(timestamp=timestamp(t_ns), frame_id="map", poses=[pose(*p) for p in xy])


def sensor_transforms(frames: dict, t_ns: int) -> Any:
    """``base_link`` -> each frame, at its ``(x, y, z)`` mounting, unrotated."""
    fm = messages()

    return fm.FrameTransforms(
        transforms=[
            fm.FrameTransform(
                timestamp=timestamp(t_ns),
                parent_frame_id="base_link",
                child_frame_id=frame,
                translation=fm.Vector3(x=x, y=y, z=z),
                rotation=quaternion(),
            )
            for frame, (x, y, z) in frames.items()
        ]
    )


def robot_pose(x: float, y: float, yaw: float, t_ns: int) -> tuple[Any, Any]:
    """The robot's pose in ``map`` and the transform ``map`` -> ``base_link`` that places it."""
    fm = messages()

    ts = timestamp(t_ns)
    transform = fm.FrameTransform(
        timestamp=ts,
        parent_frame_id="map",
        child_frame_id="base_link",
        translation=fm.Vector3(x=float(x), y=float(y), z=0.0),
        rotation=quaternion(yaw),
    )
    return fm.PoseInFrame(timestamp=ts, frame_id="map", pose=pose(x, y, yaw)), fm.FrameTransforms(
        transforms=[transform]
    )


def location_fix(lat: float, lon: float, t_ns: int) -> Any:
    """A WGS84 fix of frame ``gps``."""
    fm = messages()

    return fm.LocationFix(
        timestamp=timestamp(t_ns), frame_id="gps", latitude=float(lat), longitude=float(lon), altitude=0.0
    )


def edge_lines(a: np.ndarray, b: np.ndarray, offset_m: float) -> list:
    """The end points of one segment per directed edge ``a -> b``, ``offset_m`` to its right (so
    both directions show) and short of the waypoints at either end.
    """
    fm = messages()

    d = b - a
    n = np.column_stack([d[:, 1], -d[:, 0]]) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]
    off = n * offset_m
    p0, p1 = a + off + EDGE_INSET * d, b + off - EDGE_INSET * d
    return [fm.Point3(x=float(x), y=float(y), z=0.05) for pair in zip(p0, p1) for x, y in pair]


def layer_scene(name: str, points: list, values: np.ndarray, t_ns: int) -> Any:
    """A cost layer as coloured segments (:func:`edge_lines`), green (cost 1) to red (10); the
    values in the entity's metadata.
    """
    fm = messages()

    u = np.clip((values - 1.0) / 9.0, 0.0, 1.0)
    colors = [fm.Color(r=float(k), g=float(1.0 - k), b=0.1, a=0.9) for k in u for _ in (0, 1)]
    line = fm.LinePrimitive(
        type=fm.LinePrimitiveLineType.LineList,
        pose=pose(0.0, 0.0),
        thickness=0.25,
        scale_invariant=False,
        points=points,
        colors=colors,
    )
    ent = fm.SceneEntity(
        timestamp=timestamp(t_ns),
        frame_id="map",
        id=f"layer_{name}",
        lines=[line],
        metadata=[fm.KeyValuePair(key="values", value=",".join(f"{v:.6g}" for v in values))],
    )
    return fm.SceneUpdate(entities=[ent])
