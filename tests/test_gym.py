"""``gymnasium.make("spikenav/Park-v0", world=...)``: Gymnasium's own checker, seeding, registration."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed (pip install spikenav[gym])")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import spikenav  # noqa: E402,F401  (registers the environment)

SMALL = dict(rows=4, cols=4, root_zones=(), n_pedestrians=1)


def test_import_spikenav_imports_neither_gymnasium_nor_mujoco_and_still_registers():
    code = (
        "import sys, spikenav; assert 'gymnasium' not in sys.modules and 'mujoco' not in sys.modules; "
        "import gymnasium; assert 'spikenav/Park-v0' in gymnasium.registry; print('ok')"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
    # and the other order: Gymnasium first
    code = "import gymnasium, spikenav; assert 'spikenav/Park-v0' in gymnasium.registry; print('ok')"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_park_env_passes_gymnasiums_checker():
    env = gymnasium.make("spikenav/Park-v0", world="park")
    check_env(env.unwrapped, skip_render_check=True)


def test_park_episode_reaches_the_goal_by_walking_toward_it():
    env = gymnasium.make("spikenav/Park-v0", world="park", **SMALL)
    from spikenav.gym.env import DIRECTIONS

    obs, info = env.reset(seed=3)
    g = env.unwrapped.world.graph
    total, terminated = 0.0, False
    for _ in range(30):
        (r, c), (gr, gc) = g.cell(info["node"]), g.cell(info["goal"])
        obs, reward, terminated, truncated, info = env.step(
            DIRECTIONS.index((int(np.sign(gr - r)), int(np.sign(gc - c))))
        )
        total += reward
        assert reward < 0  # every leg costs charge
        if terminated or truncated:
            break
    assert terminated and info["node"] == info["goal"] and info["distance_m"] < 1e-9 + 5.0
    assert obs["leg"][0] > 0.3 and obs["leg"][3] > 1.0  # a current and a duration were measured


def test_same_seed_same_episode():
    def episode(seed):
        env = gymnasium.make("spikenav/Park-v0", world="park", **SMALL)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs["position"].tolist()]
        for _ in range(5):
            obs, reward, *_ = env.step(env.action_space.sample())
            out.append((obs["position"].tolist(), reward))
        return out

    assert episode(7) == episode(7)
    assert episode(7) != episode(8)


needs_mujoco = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None,
    reason="the mujoco extra is not installed (pip install spikenav[mujoco])",
)


@needs_mujoco
def test_mujoco_env_waypoint_mode_passes_gymnasiums_checker():
    env = gymnasium.make("spikenav/Park-v0", world="mujoco", **SMALL)
    check_env(env.unwrapped, skip_render_check=True)


@needs_mujoco
def test_mujoco_env_velocity_mode_passes_the_checker_and_moves_the_robot():
    env = gymnasium.make("spikenav/Park-v0", world="mujoco", action="velocity", **SMALL)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs["scan"].shape == (541,) and obs["imu"].shape == (9,)
    x0 = np.array(info["pose"][:2])
    for _ in range(30):  # 3 s at 0.5 m/s straight ahead
        obs, reward, terminated, truncated, info = env.step(np.array([0.25, 0.0], np.float32))
    moved = np.linalg.norm(np.array(info["pose"][:2]) - x0)
    assert moved == pytest.approx(1.4, abs=0.35)
    assert obs["current_A"].min() > 0.4 and np.abs(obs["wheel_speed"] - 0.5 / 0.098).max() < 0.5


def test_velocity_mode_needs_a_physics_world():
    from spikenav.gym.env import GymEnvError

    with pytest.raises(GymEnvError, match="physics world"):
        gymnasium.make("spikenav/Park-v0", world="park", action="velocity")
    with pytest.raises(GymEnvError, match="action must be"):
        gymnasium.make("spikenav/Park-v0", world="park", action="torque")
