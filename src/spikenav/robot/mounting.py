"""Which way up the IMU is mounted, read from gravity in its own readings.

An IMU's orientation is referenced to gravity: on ground a robot can drive, the roll read with
the right mounting is small, and with the wrong one it is about +/-pi (the paper's Jackal
carries its IMU upside down; ``[imu] upside_down`` says so). The guards would hold every such
reading as a tilt beyond the limit, and the slope would come out from pitch alone: half its
value, silently. So the mounting is checked first and a mismatch is refused with one line that
names the setting that fits. When the message carries it, the accelerometer's gravity (+g on
the IMU's z axis upright, -g upside down) is named as the second witness.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from spikenav.core.errors import SpikenavError

#: Share of readings with ``|roll| > pi/2`` that says the mounting is the other way up.
FLIPPED_SHARE = 0.5
STANDARD_GRAVITY = 9.80665


class ImuMountingError(SpikenavError, ValueError):
    """The IMU's readings say it is mounted the other way up than configured."""


def flipped_share(roll: npt.ArrayLike) -> float:
    """Share of finite roll readings (as converted with the configured mounting) beyond +/-pi/2."""
    r = np.asarray(roll, dtype=np.float64)
    r = r[np.isfinite(r)]
    return float(np.mean(np.abs(r) > math.pi / 2)) if r.size else 0.0


def gravity_z(acc_z: npt.ArrayLike) -> float | None:
    """Median accelerometer z (m/s^2) when it reads about one g (None: no usable acceleration)."""
    a = np.asarray(acc_z, dtype=np.float64)
    a = a[np.isfinite(a)]
    if not a.size:
        return None
    m = float(np.median(a))
    return m if abs(abs(m) - STANDARD_GRAVITY) < 0.3 * STANDARD_GRAVITY else None


def check_mounting(
    roll: npt.ArrayLike, upside_down: bool | None, where: str, acc_z: npt.ArrayLike | None = None
) -> None:
    """Refuse readings whose roll says the IMU is the other way up.

    Parameters
    ----------
    roll : array
        Roll readings converted with the configured mounting.
    upside_down : bool or None
        The configured ``[imu] upside_down`` (None: not known here; the line says to flip it).
    where : str
        The topic or bag the readings came from (named in the line).
    acc_z : array, optional
        Raw accelerometer z readings, body frame (named as evidence when they read about one g).

    Raises
    ------
    ImuMountingError
        Most readings roll beyond +/-90 degrees.
    """
    share = flipped_share(roll)
    if share <= FLIPPED_SHARE:
        return
    fits = (
        "upside_down = true"
        if upside_down is False
        else "upside_down = false"
        if upside_down
        else "the other [imu] upside_down setting"
    )
    g = gravity_z(acc_z) if acc_z is not None else None
    gravity = f", accelerometer z {g:+.1f} m/s^2" if g is not None else ""
    raise ImuMountingError(
        f"{where}: {100 * share:.0f}% of IMU readings roll beyond +/-90 deg{gravity}: the IMU "
        f"is mounted the other way up; set [imu] {fits} in the topic map"
    )
