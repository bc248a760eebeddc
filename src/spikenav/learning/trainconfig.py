"""The settings of one training run (``RUN/config.json``), and their checks.

``eprop_trace`` is the deprecated former name of the rule (``"released"`` = ``"incoming"``); a
run saved before ``eprop_rule`` existed resumes with the rule and the isotropic exploration it
was started with (:meth:`TrainConfig.validate`). :func:`settle_config` checks a saved run's settings
against a call's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from spikenav.core.layers import Calibration
from spikenav.core.limits import MAX_TRIALS
from spikenav.learning import eprop
from spikenav.learning.explore import EXPLORATIONS, LEVY_BETA, LEVY_SCALE_WAYPOINTS
from spikenav.learning.rules import RULES, TRAINING_RULE
from spikenav.learning.step import LEGS
from spikenav.runs.folder import RunError, read_run_config
from spikenav.worlds.park.faults import SensorFaults

if TYPE_CHECKING:
    from spikenav.runs.recording import Recording

#: Which leg's costs a waypoint entered learns from: its own, or the one before.
EPROP_LEGS = LEGS
#: The deprecated ``eprop_trace`` names -> rules.
TRACE_RULES = {"text": "text", "released": "incoming"}


def _is_int(v: object) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


@dataclass
class TrainConfig:
    """Settings of one training run (saved in ``RUN/config.json``).

    Examples
    --------
    >>> from spikenav.learning.trainconfig import TrainConfig
    >>> config = TrainConfig(trials=5, seed=3)
    >>> config.validate()
    >>> config.eprop_rule, config.exploration
    ('driven', 'released')
    >>> TrainConfig(eprop_trace="released").rule
    'incoming'
    """

    world: str = "park"
    trials: int = 350
    seed: int = 0
    calibration_drives: int = 40
    delta: float = eprop.DELTA
    tau: float = eprop.TAU
    levy_beta: float = LEVY_BETA
    levy_scale: float = LEVY_SCALE_WAYPOINTS
    world_overrides: dict[str, Any] = field(default_factory=dict)
    #: Sensor faults to inject, as :meth:`spikenav.worlds.SensorFaults.to_dict` (``{}``: none).
    faults: dict[str, Any] = field(default_factory=dict)
    #: Deprecated name of the rule (``"text"``, ``"released"`` = ``"incoming"``); None: not given.
    eprop_trace: str | None = None
    #: Which leg's costs a waypoint learns from (:data:`EPROP_LEGS`): ``"own"`` or ``"previous"``.
    eprop_legs: str = "own"
    #: The E-prop rule (:data:`spikenav.learning.rules.RULES`); None: from ``eprop_trace``, else ``"driven"``.
    eprop_rule: str | None = None
    #: Goal selection (:data:`spikenav.learning.explore.EXPLORATIONS`); None: ``"released"`` (``"isotropic"``
    #: for a run saved before this setting existed, i.e. with ``eprop_trace`` and no ``eprop_rule``).
    exploration: str | None = None

    @property
    def rule(self) -> str:
        """The E-prop rule: ``eprop_rule``, else the one the deprecated ``eprop_trace`` names, else ``"driven"``."""
        if self.eprop_rule:
            return self.eprop_rule
        return TRACE_RULES.get(self.eprop_trace or "", TRAINING_RULE)

    def validate(self) -> None:
        """Refuse settings no run can use.

        Resolves ``eprop_rule`` and ``exploration`` when they are None.

        Raises
        ------
        RunError
            Negative or absurd counts, a seed numpy rejects, a learning rate outside (0, 1],
            a non-positive or infinite tau, an unknown E-prop rule, trace, leg pairing or exploration.
        FaultConfigError
            Malformed ``faults``.
        """
        if not _is_int(self.trials) or not 1 <= self.trials <= MAX_TRIALS:
            raise RunError(f"--trials must be an integer in [1, {MAX_TRIALS}], got {self.trials!r}")
        if not _is_int(self.seed) or not 0 <= self.seed < 2**63:
            raise RunError(f"--seed must be an integer in [0, 2**63), got {self.seed!r}")
        if not _is_int(self.calibration_drives) or not 2 <= self.calibration_drives <= 10_000:
            raise RunError("calibration needs between 2 and 10000 drives")
        if not (0.0 < float(self.delta) <= 1.0):
            raise RunError(f"the learning rate delta must be in (0, 1], got {self.delta!r}")
        if not (0.0 < float(self.tau) < float("inf")):
            raise RunError(f"the eligibility time constant tau must be positive and finite, got {self.tau!r}")
        if self.eprop_trace is not None and self.eprop_trace not in TRACE_RULES:
            raise RunError(f"--eprop-trace must be one of {', '.join(TRACE_RULES)}, got {self.eprop_trace!r}")
        saved_before_rules = self.eprop_trace is not None and self.eprop_rule is None
        if self.eprop_rule is None:
            self.eprop_rule = self.rule
        if self.exploration is None:
            self.exploration = "isotropic" if saved_before_rules else "released"
        if self.eprop_rule not in RULES:
            raise RunError(f"--eprop-rule must be one of {', '.join(RULES)}, got {self.eprop_rule!r}")
        if self.exploration not in EXPLORATIONS:
            raise RunError(f"--exploration must be one of {', '.join(EXPLORATIONS)}, got {self.exploration!r}")
        if self.eprop_legs not in EPROP_LEGS:
            raise RunError(f"--eprop-legs must be one of {', '.join(EPROP_LEGS)}, got {self.eprop_legs!r}")
        SensorFaults.from_dict(self.faults)


def settle_config(
    run: Path,
    config: TrainConfig | None,
    resume: bool,
    trials: int | None,
    seed: int | None,
    faults: SensorFaults | None,
    recording: Recording | None,
) -> tuple[TrainConfig, dict[str, Calibration] | None]:
    """The run's settings (a saved run's, checked against the call's) and, on resume, its calibration.

    Parameters
    ----------
    run : Path
        The run directory; a ``config.json`` there means a saved run.
    config : TrainConfig, optional
        Settings of a new run (ignored for a saved one).
    resume, trials, seed, faults, recording
        As :func:`spikenav.learning.agent.train` takes them.

    Returns
    -------
    config : TrainConfig
        Validated.
    calibration : dict or None
        The saved run's calibration; None for a new run (it is measured when the run begins).

    Raises
    ------
    RunError
        A saved run without ``resume``, or a seed, faults or recording that conflict with it.
    """
    config = config or TrainConfig()
    calibration = None
    if (run / "config.json").exists():
        if not resume:
            raise RunError(f"{run} already holds a run; pass --resume to continue it or choose another --out")
        _saved, loaded, calibration = read_run_config(run, TrainConfig, Calibration)
        saved_cfg = cast(TrainConfig, loaded)
        if seed is not None and seed != saved_cfg.seed:
            raise RunError(f"{run} was started with seed {saved_cfg.seed}, not {seed}")
        if faults is not None and faults != SensorFaults.from_dict(saved_cfg.faults):
            raise RunError(
                f"{run} was started with sensor faults {saved_cfg.faults or 'none'}, not {faults.to_dict() or 'none'}"
            )
        if trials is not None:
            saved_cfg.trials = trials
        config = saved_cfg
        if recording is not None:
            raise RunError("--bag, --mcap and --live record a run from its first trial; not with --resume")
    else:
        if seed is not None:
            config.seed = seed
        if trials is not None:
            config.trials = trials
        if faults is not None:
            config.faults = faults.to_dict()
    config.validate()
    return config, calibration
