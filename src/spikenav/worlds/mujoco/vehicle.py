"""The Jackal and the park as an MJCF model, built in code.

The vehicle follows Clearpath's published Jackal figures: 17 kg, 508 x 430 x 250 mm, wheel
radius 0.098 m, top speed 2.0 m/s, four wheels, one motor per side (skid steer). Each wheel is
a hinge driven by a velocity actuator (a proportional speed loop, torque limited), with
viscous drive-train damping; the wheels touch a heightfield of the park's terrain.

Geom groups: 0 ground and robot, 1 static obstacles (trees, benches, barriers), 2 people. The
LiDAR casts rays only against groups 1 and 2; the ground returns come from the terrain
function (:mod:`spikenav.worlds.mujoco.sensors`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Geom groups.
G_GROUND, G_STATIC, G_PEOPLE = 0, 1, 2

#: Surface id (as :data:`spikenav.worlds.SURFACES`) -> (sliding friction, rolling resistance
#: coefficient): grass, paved, dirt, root zones. The rolling resistance acts as a Coulomb
#: friction torque in each wheel's hinge, ``crr * (m g / 4) * r`` (MuJoCo's contact rolling
#: friction, condim 6, costs 40 % more per step for the same effect on flat ground).
SURFACE_FRICTION = (
    (0.65, 0.05),
    (0.90, 0.015),
    (0.75, 0.03),
    (0.20, 0.30),
)


@dataclass(frozen=True)
class Jackal:
    """Physical figures of the vehicle (SI units)."""

    mass_kg: float = 17.0
    length_m: float = 0.508
    width_m: float = 0.430
    height_m: float = 0.250
    wheel_radius_m: float = 0.098
    wheel_width_m: float = 0.05
    wheel_mass_kg: float = 0.5
    wheelbase_m: float = 0.262
    track_m: float = 0.3765
    clearance_m: float = 0.065
    top_speed_mps: float = 2.0
    #: Proportional gain of each wheel's speed loop [N m per rad/s].
    speed_gain: float = 8.0
    #: DC motor torque-speed line per wheel: stall torque [N m] and no-load wheel speed
    #: [rad/s] (1.5x the top speed's); the torque limit at wheel speed w is
    #: ``stall * (1 - |w| / no_load)``, at least ``min_torque_fraction`` of the stall torque.
    stall_torque_Nm: float = 4.0
    no_load_speed: float = 1.5 * 2.0 / 0.098
    min_torque_fraction: float = 0.1
    #: Viscous drive-train loss per wheel [N m per rad/s].
    wheel_damping: float = 0.02
    #: Motor and gearbox inertia reflected to each wheel [kg m^2] (rotor inertia x ratio^2).
    wheel_armature: float = 0.04
    #: Wheel torque per ampere of one side's motor [N m/A] (both wheels of a side on one motor).
    torque_per_A: float = 1.18
    #: Motor current at no load [A].
    no_load_current_A: float = 0.4
    #: Fraction of the braking torque's current that shows as drawn current (regeneration).
    regen_fraction: float = 0.3
    #: Skid-steer track multiplier: commanded turn rates are converted to wheel speeds with
    #: ``track * slip_track_factor`` (as the Clearpath driver's wheel_separation_multiplier).
    slip_track_factor: float = 2.0

    @property
    def max_wheel_speed(self) -> float:
        """Wheel angular speed at top speed [rad/s]."""
        return self.top_speed_mps / self.wheel_radius_m


#: Wheel names in actuator order: left side first, then right.
WHEELS = ("front_left", "rear_left", "front_right", "rear_right")


def _vehicle_xml(j: Jackal, lidar_height_m: float) -> str:
    chassis_mass = j.mass_kg - 4 * j.wheel_mass_kg
    z0 = j.clearance_m - j.wheel_radius_m  # chassis bottom relative to the axle plane
    z1 = j.height_m - j.wheel_radius_m
    hz = 0.5 * (z1 - z0)
    wx, wy = 0.5 * j.wheelbase_m, 0.5 * j.track_m
    wheels = []
    for name in WHEELS:
        x = wx if name.startswith("front") else -wx
        y = wy if name.endswith("left") else -wy
        wheels.append(f"""
      <body name="{name}" pos="{x} {y} 0">
        <joint name="{name}" type="hinge" axis="0 1 0" damping="{j.wheel_damping}" armature="{j.wheel_armature}"/>
        <geom name="{name}" class="wheel" mass="{j.wheel_mass_kg}"/>
      </body>""")
    return f"""
    <body name="base" pos="0 0 1">
      <freejoint name="base"/>
      <geom name="chassis" type="box" size="{0.5 * j.length_m} {0.5 * (j.track_m - j.wheel_width_m) - 0.005} {hz}"
            pos="0 0 {z0 + hz}" mass="{chassis_mass}" rgba="0.95 0.75 0.1 1" contype="1" conaffinity="3"/>
      <site name="imu" pos="0 0 0"/>
      <camera name="chase" pos="-2.4 0 1.1" xyaxes="0 -1 0 0.34 0 0.94" fovy="60"/>
      <site name="lidar" pos="0.12 0 {lidar_height_m - j.wheel_radius_m}"/>
      {"".join(wheels)}
    </body>"""


def _statics_xml(trees: np.ndarray, boxes: np.ndarray) -> str:
    """Trees (3 m cylinders the LiDAR sees) and boxes, as :func:`scene_xml` takes them."""
    statics = []
    for k, (x, y, zg, r) in enumerate(np.asarray(trees, float).reshape(-1, 4)):
        statics.append(
            f'<geom name="tree{k}" type="cylinder" size="{r} 1.5" pos="{x} {y} {zg + 1.4}" '
            f'group="{G_STATIC}" rgba="0.4 0.25 0.1 1" contype="2" conaffinity="1"/>'
        )
    for k, (x, y, zg, hl, hd, h, yaw, _vis) in enumerate(np.asarray(boxes, float).reshape(-1, 8)):
        statics.append(
            f'<geom name="box{k}" type="box" size="{hl} {hd} {0.5 * h + 0.1}" '
            f'pos="{x} {y} {zg + 0.5 * h - 0.1}" euler="0 0 {yaw}" group="{G_STATIC}" '
            f'rgba="0.5 0.5 0.55 1" contype="2" conaffinity="1"/>'
        )
    return "".join(statics)


def _people_xml(n_people: int) -> str:
    """Mocap bodies of the people: cylinders that do not collide, parked under the ground."""
    return "".join(
        f'<body name="person{k}" mocap="true" pos="0 0 -10"><geom name="person{k}" type="cylinder" '
        f'size="0.25 0.85" group="{G_PEOPLE}" contype="0" conaffinity="0" rgba="0.2 0.3 0.8 1"/></body>'
        for k in range(int(n_people))
    )


def _actuators_xml(j: Jackal) -> str:
    """One velocity servo per wheel, its torque capped at the motor's stall torque."""
    return "".join(
        f'<velocity name="{n}" joint="{n}" kv="{j.speed_gain}" ctrlrange="{-j.max_wheel_speed} {j.max_wheel_speed}" '
        f'forcerange="{-j.stall_torque_Nm} {j.stall_torque_Nm}"/>'
        for n in WHEELS
    )


def scene_xml(
    j: Jackal,
    *,
    hfield_shape: tuple[int, int],
    hfield_size: tuple[float, float, float, float],
    hfield_pos: tuple[float, float, float],
    trees: np.ndarray,
    boxes: np.ndarray,
    n_people: int,
    lidar_height_m: float,
    timestep_s: float = 0.005,
) -> str:
    """The whole scene as MJCF.

    Parameters
    ----------
    j : Jackal
    hfield_shape : (nrow, ncol)
        Heightfield samples (rows along y).
    hfield_size : (radius_x, radius_y, elevation, base)
        MuJoCo's heightfield size.
    hfield_pos : (x, y, z)
        Centre of the heightfield; z is the height of a normalized sample of 0.
    trees : (n, 4) array
        Vertical cylinders ``x, y, z_ground, radius``: 3 m tall, seen by the LiDAR.
    boxes : (m, 8) array
        Boxes ``x, y, z_ground, half_length, half_depth, height, yaw, visible_flag`` (benches,
        placed obstacles and barriers).
    n_people : int
        Moving people (mocap bodies, 1.7 m cylinders of radius 0.25 m that do not collide).
    lidar_height_m : float
        Scan plane height above the ground when standing level.
    timestep_s : float
        Physics step.
    """
    nrow, ncol = hfield_shape
    rx, ry, ez, base = hfield_size
    px, py, pz = hfield_pos
    r = j.wheel_radius_m
    statics = _statics_xml(trees, boxes)
    people = _people_xml(n_people)
    actuators = _actuators_xml(j)
    sensors = (
        '<framequat name="imu_quat" objtype="site" objname="imu"/><gyro name="imu_gyro" site="imu"/>'
        '<accelerometer name="imu_acc" site="imu"/><framepos name="pos" objtype="site" objname="imu"/>'
    )
    return f"""<mujoco model="spikenav_jackal">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep_s}" integrator="implicitfast" cone="pyramidal" iterations="8" ls_iterations="8">
    <flag warmstart="enable"/>
  </option>
  <default>
    <default class="wheel">
      <geom type="sphere" size="{r}" condim="3" friction="0.8 0.0 0.0"
            contype="1" conaffinity="1" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>
  <visual><global offwidth="640" offheight="480"/><map znear="0.0005" zfar="2"/><headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/></visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.95" rgb2="0.95 0.95 1" width="32" height="32"/>
    <texture name="lawn" type="2d" builtin="checker" rgb1="0.33 0.55 0.27" rgb2="0.30 0.50 0.25" width="64" height="64"/>
    <material name="lawn" texture="lawn" texrepeat="{rx} {ry}"/>
    <hfield name="terrain" nrow="{nrow}" ncol="{ncol}" size="{rx} {ry} {ez} {base}"/>
  </asset>
  <worldbody>
    <geom name="ground" type="hfield" hfield="terrain" pos="{px} {py} {pz}" friction="0.01 0 0" condim="3"
          group="{G_GROUND}" contype="1" conaffinity="1" material="lawn"/>
    {statics}
    {people}
    {_vehicle_xml(j, lidar_height_m)}
  </worldbody>
  <actuator>{actuators}</actuator>
  <sensor>{sensors}</sensor>
</mujoco>"""
