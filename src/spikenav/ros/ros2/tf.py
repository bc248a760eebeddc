"""The robot's pose in the map frame from TF: the newest transform of every frame, chained.

A small tree of the latest ``/tf`` and ``/tf_static`` transforms (child -> parent). The pose
of the base frame in the map frame is the chain of transforms from the base frame up to the
map frame (``map -> odom -> base_link`` on a Nav2 robot; any chain works), composed in 3-D
and reduced to (x, y, yaw). Its stamp is the oldest stamp of the chain's dynamic transforms:
the pose is known only as of then. No interpolation: the newest transforms are used, as a
controller running at the TF rate would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from spikenav.core.errors import SpikenavError
from spikenav.robot.units import quat_mul
from spikenav.ros.ros1.convert import stamp_ns


class MissingTransformError(SpikenavError):
    """The TF tree lacks a transform the pose needs."""


@dataclass
class _Edge:
    parent: str
    t: tuple  # translation x, y, z
    q: tuple  # rotation x, y, z, w
    stamp_ns: int
    static: bool


def _rotate(q, v):
    x, y, z, _w = quat_mul(quat_mul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return x, y, z


class TfBuffer:
    """Latest transform per child frame; :meth:`pose` chains them."""

    def __init__(self):
        self.edges: dict[str, _Edge] = {}

    def add(self, msg, static: bool) -> set[str]:
        """Take a ``tf2_msgs/TFMessage``; the child frames it set."""
        changed = set()
        for ts in msg.transforms:
            child = ts.child_frame_id.lstrip("/")
            tr, rot = ts.transform.translation, ts.transform.rotation
            n = math.sqrt(rot.x**2 + rot.y**2 + rot.z**2 + rot.w**2)
            if not child or not n or not all(math.isfinite(v) for v in (tr.x, tr.y, tr.z, n)):
                continue  # an unusable transform is ignored, as tf2 refuses it
            self.edges[child] = _Edge(
                ts.header.frame_id.lstrip("/"),
                (tr.x, tr.y, tr.z),
                (rot.x / n, rot.y / n, rot.z / n, rot.w / n),
                stamp_ns(ts.header.stamp),
                static,
            )
            changed.add(child)
        return changed

    def chain(self, target: str, source: str) -> list[str]:
        """Frames from ``source`` up to ``target`` (both included).

        Raises
        ------
        MissingTransformError
            Naming the first transform not known.
        """
        frames = [source]
        while frames[-1] != target:
            edge = self.edges.get(frames[-1])
            if edge is None:
                have = (
                    f" (known: {', '.join(sorted(f'{e.parent} -> {c}' for c, e in self.edges.items()))})"
                    if self.edges
                    else " (no transform received)"
                )
                above = f"{target} -> {frames[-1]}" if len(frames) == 1 else f"{target} -> ... -> {frames[-1]}"
                raise MissingTransformError(
                    f"no transform {above}: nothing on /tf or /tf_static gives the parent of frame {frames[-1]!r}{have}"
                )
            if edge.parent in frames or len(frames) > 64:
                raise MissingTransformError(f"TF frames form a loop at {edge.parent!r}")
            frames.append(edge.parent)
        return frames

    def pose(self, target: str, source: str) -> tuple[float, float, float, int]:
        """(x, y, yaw, stamp ns) of frame ``source`` in frame ``target``.

        Raises
        ------
        MissingTransformError
        """
        frames = self.chain(target, source)
        t, q = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
        stamps = []
        for child in frames[:-1]:  # p_parent = R p_child + t: compose from the base frame upwards
            e = self.edges[child]
            r = _rotate(e.q, t)
            t = (r[0] + e.t[0], r[1] + e.t[1], r[2] + e.t[2])
            q = quat_mul(e.q, q)
            if not e.static:
                stamps.append(e.stamp_ns)
        x, y, z, w = q
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        stamp = min(stamps) if stamps else max((self.edges[c].stamp_ns for c in frames[:-1]), default=0)
        return t[0], t[1], yaw, stamp

    def on_chain(self, changed: set[str], target: str, source: str) -> bool:
        """Whether a change to ``changed`` frames can move ``source`` in ``target``."""
        try:
            return bool(changed & set(self.chain(target, source)[:-1]))
        except MissingTransformError:
            return False
