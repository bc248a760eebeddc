"""Checkpointing a world: its generator, the true pose, the robot's memory, pedestrians, scenario.

The saved ``robot`` list keeps the layout it had before the robot got its own package (world
and robot state interleaved, 25 numbers; version 1: the first 14), so old checkpoints load and
new ones are byte-for-byte what they were.
"""

from __future__ import annotations

import numpy as np

from spikenav.core.layers import Calibration
from spikenav.robot import state as robot_state
from spikenav.worlds.park.config import WorldConfig, WorldError
from spikenav.worlds.park.faults import SensorFaults
from spikenav.worlds.park.host import ParkHost
from spikenav.worlds.park.indices import GEX, GEY, N_STATE, N_STATE_V1, N_WSTATE, PSI, TICK, VPREV, T, X, Y

#: Version 2 added the robot's reading memory to the robot state and the fault settings;
#: version 1 states still load (the memory starts from the pose, as after a reset).
STATE_VERSION = 2

# saved index -> (0 world / 1 robot, index)
_LAYOUT = [
    (0, X),
    (0, Y),
    (0, PSI),
    (1, robot_state.EX),
    (1, robot_state.EY),
    (0, GEX),
    (0, GEY),
    (0, T),
    (0, TICK),
    (1, robot_state.AVOID),
    (1, robot_state.ADIR),
    (1, robot_state.MODE),
    (1, robot_state.WASBLK),
    (0, VPREV),
    (1, robot_state.LGX),
    (1, robot_state.LGY),
    (1, robot_state.LGAGE),
    (1, robot_state.HPREV),
    (1, robot_state.WCMD),
    (1, robot_state.LPITCH),
    (1, robot_state.LROLL),
    (1, robot_state.LCUR),
    (1, robot_state.HIN),
    (1, robot_state.HBLK),
    (1, robot_state.HSIDE),
]
assert len(_LAYOUT) == N_STATE


def pack_state(W: np.ndarray, R: np.ndarray) -> np.ndarray:
    """World and robot state in the saved layout."""
    return np.array([(W, R)[part][i] for part, i in _LAYOUT])


def unpack_state(st: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`pack_state`; a version 1 state (14 numbers) gets its memory from the pose."""
    W, R = np.zeros(N_WSTATE), robot_state.new_state()
    for k, v in enumerate(st):
        part, i = _LAYOUT[k]
        (W, R)[part][i] = v
    if len(st) == N_STATE_V1:
        robot_state.restart_memory(R, W[PSI])
    R[robot_state.PSIM] = R[robot_state.HPREV]
    return W, R


class StateMixin:
    """:meth:`state_dict` and :meth:`load_state_dict` of :class:`~spikenav.worlds.World`."""

    # ------------------------------------------------------------------ checkpointing
    def state_dict(self: ParkHost) -> dict:
        """JSON-serialisable state: rng, robot, pedestrians, clock and scenario changes."""
        return {
            "version": STATE_VERSION,
            "world": self.name,
            "seed": self.seed,
            "config": self.config.to_dict(),
            "rng": self.rng.bit_generator.state,
            "robot": [float(v) for v in pack_state(self._W, self._R)],
            "robot_node": int(self.robot_node),
            "pedestrians": self._peds.tolist(),
            "scenario": {
                "obstacles": [list(o) for o in self._obstacles],
                "closed_edges": sorted([list(e) for e in self._closed_edges]),
                "closed_nodes": sorted(self._closed_nodes),
            },
            "calibration": None
            if self._calibration is None
            else {k: v.to_dict() for k, v in self._calibration.items()},
            "faults": self.faults.to_dict(),
        }

    def load_state_dict(self: ParkHost, d: dict) -> None:
        """Restore :meth:`state_dict` output into a world built with the same name, seed and config."""
        try:
            version = d["version"]
            if version not in (1, STATE_VERSION):
                raise WorldError(f"unsupported world state version {version!r}")
            # Fields added to WorldConfig after a state was saved count as their defaults.
            saved_config = {**WorldConfig().to_dict(), **d["config"]} if version == 1 else d["config"]
            if d["world"] != self.name or int(d["seed"]) != self.seed or saved_config != self.config.to_dict():
                raise WorldError("world state is from a different world (name, seed or config differ)")
            if SensorFaults.from_dict(d.get("faults")) != self.faults:
                raise WorldError("world state was saved with other sensor faults")
            rng = np.random.default_rng()
            rng.bit_generator.state = d["rng"]
            st = np.asarray(d["robot"], dtype=np.float64)
            peds = np.asarray(d["pedestrians"], dtype=np.float64).reshape(-1, 4)
            n_state = N_STATE_V1 if version == 1 else N_STATE
            if st.shape != (n_state,) or peds.shape != self._peds.shape:
                raise WorldError("world state has the wrong robot or pedestrian shape")
            W, R = unpack_state(st)
            sc = d["scenario"]
            obstacles = [(float(x), float(y), float(r), bool(v)) for x, y, r, v in sc["obstacles"]]
            closed_edges = {(int(a), int(b)) for a, b in sc["closed_edges"]}
            closed_nodes = {int(v) for v in sc["closed_nodes"]}
            node = self._check_node(d["robot_node"])
            cal = d.get("calibration")
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, WorldError):
                raise
            raise WorldError(f"malformed world state: {exc}") from None
        self.rng = rng
        self._W[:] = W
        self._R[:] = R
        self._peds[:] = peds
        self.robot_node = node
        self._obstacles, self._closed_edges, self._closed_nodes = obstacles, closed_edges, closed_nodes
        self._calibration = None if cal is None else {k: Calibration(**v) for k, v in cal.items()}
        self._rebuild_scenario()
