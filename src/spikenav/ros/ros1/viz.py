"""What rviz shows: the planned path (``nav_msgs/Path``) and the learned map (``MarkerArray``).

Frame ``map`` is the waypoint graph's local east/north plane (metres from the graph's origin,
the frame the fixes are converted into). The learned map is one ``LINE_LIST`` marker per
cost layer (namespace = layer name) plus ``combined`` (the sum rescaled to [1, 10], what the
planner uses): each directed edge is drawn from its source waypoint to the midpoint, so both
directions of a leg are visible, coloured green (cost 1) to red (cost 10). A ``SPHERE_LIST``
marks the waypoints.
"""

from __future__ import annotations

import numpy as np

from spikenav.ros.ros1.rospy_lib import msg_class

FRAME = "map"


def _ros1_classes():
    return {
        "Point": msg_class("geometry_msgs/Point"),
        "PoseStamped": msg_class("geometry_msgs/PoseStamped"),
        "Path": msg_class("nav_msgs/Path"),
        "ColorRGBA": msg_class("std_msgs/ColorRGBA"),
        "Marker": msg_class("visualization_msgs/Marker"),
        "MarkerArray": msg_class("visualization_msgs/MarkerArray"),
    }


def _color(cost: float, ColorRGBA):
    u = float(np.clip((cost - 1.0) / 9.0, 0.0, 1.0))
    return ColorRGBA(r=u, g=1.0 - u, b=0.1, a=1.0)


def path_msg(graph, nodes, stamp, classes: dict | None = None):
    """``nav_msgs/Path`` through the waypoints ``nodes`` (ids of ``graph``); ``classes``: the
    message classes by name (default rospy's; ROS 2 passes its own).
    """
    c = classes or _ros1_classes()
    PoseStamped, Path = c["PoseStamped"], c["Path"]

    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME
    for n in nodes:
        p = PoseStamped()
        p.header.stamp = stamp
        p.header.frame_id = FRAME
        p.pose.position.x, p.pose.position.y = float(graph.xy[n, 0]), float(graph.xy[n, 1])
        p.pose.orientation.w = 1.0
        msg.poses.append(p)
    return msg


def map_msg(model, stamp, line_width: float = 0.4, classes: dict | None = None):
    """``visualization_msgs/MarkerArray`` of every learned layer, ``combined`` and the waypoints."""
    c = classes or _ros1_classes()
    Point, Marker, MarkerArray, ColorRGBA = c["Point"], c["Marker"], c["MarkerArray"], c["ColorRGBA"]

    g = model.graph
    src, dst = g.edge_src, g.edge_dst
    a = g.xy[src]
    mid = 0.5 * (g.xy[src] + g.xy[dst])
    out = MarkerArray()
    layers = [(name, model.layers[name]) for name in model.layers.names]
    layers.append(("combined", model.layers.combine(model.layers.names)))
    for k, (name, values) in enumerate(layers):
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, FRAME
        m.ns, m.id, m.type, m.action = name, k, Marker.LINE_LIST, Marker.ADD
        m.scale.x = line_width
        m.pose.orientation.w = 1.0
        z = 0.1 * k  # layers stacked slightly so each can be shown alone or together
        for e in range(g.n_edges):
            col = _color(values[e], ColorRGBA)
            m.points.append(Point(x=float(a[e, 0]), y=float(a[e, 1]), z=z))
            m.points.append(Point(x=float(mid[e, 0]), y=float(mid[e, 1]), z=z))
            m.colors.extend((col, col))
        out.markers.append(m)
    w = Marker()
    w.header.stamp, w.header.frame_id = stamp, FRAME
    w.ns, w.id, w.type, w.action = "waypoints", len(layers), Marker.SPHERE_LIST, Marker.ADD
    w.scale.x = w.scale.y = w.scale.z = 0.8
    w.pose.orientation.w = 1.0
    w.color.r = w.color.g = w.color.b = w.color.a = 1.0
    w.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in g.xy]
    out.markers.append(w)
    return out
