"""Local metres and geodetic degrees: the conversions a waypoint graph's coordinates need.

Local east/north metres live in a tangent plane at an origin; the conversions use
:mod:`pymap3d` (ENU on WGS84, height 0). Edge lengths of a geodetic graph are great-circle
distances, as the authors' released analysis computes them.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spikenav.core.arrays import FloatArray


def enu_to_geodetic(xy: npt.ArrayLike, origin: tuple[float, float]) -> FloatArray:
    """Local east/north metres -> (lat, lon) degrees, on WGS84 at ``origin`` (height 0)."""
    import pymap3d

    xy = np.asarray(xy, dtype=np.float64)
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), origin[0], origin[1], 0.0)
    return np.column_stack([lat, lon])


def geodetic_to_enu(latlon: npt.ArrayLike, origin: tuple[float, float]) -> FloatArray:
    """(lat, lon) degrees -> local east/north metres, on WGS84 at ``origin`` (height 0)."""
    import pymap3d

    latlon = np.asarray(latlon, dtype=np.float64)
    e, n, _ = pymap3d.geodetic2enu(latlon[:, 0], latlon[:, 1], np.zeros(len(latlon)), origin[0], origin[1], 0.0)
    return np.column_stack([e, n])


def haversine_m(lat1: npt.ArrayLike, lon1: npt.ArrayLike, lat2: npt.ArrayLike, lon2: npt.ArrayLike) -> FloatArray:
    """Great-circle distance in metres (mean Earth radius 6371 km), as the released analysis uses."""
    p1, l1, p2, l2 = (np.radians(np.asarray(a, dtype=np.float64)) for a in (lat1, lon1, lat2, lon2))
    a = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin((l2 - l1) / 2) ** 2
    distance: FloatArray = 2 * 6371000.0 * np.arcsin(np.sqrt(a))
    return distance
