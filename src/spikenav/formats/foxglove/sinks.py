"""Observers that feed a :class:`~spikenav.formats.foxglove.log.FoxgloveLog`: from a training run and from ``learn-bag``."""

from __future__ import annotations

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.formats.foxglove.log import FoxgloveLog


class TrainLogSink:
    """Feeds a :class:`FoxgloveLog` from a training run (used by :class:`spikenav.runs.recording.Recording`)."""

    def __init__(self, log: FoxgloveLog, epoch_ns: int):
        self.log, self.e0 = log, int(epoch_ns)

    def start(self, model) -> None:
        """Log the waypoints and the model's starting cost layers at the run's epoch."""
        self.log.waypoints(self.e0)
        self.log.layers(self.e0, model.layers)

    def plan(self, clock_ns: int, plan) -> None:
        """Log a plan's route and wave at ``clock_ns`` after the epoch."""
        self.log.plan(self.e0 + clock_ns, plan.nodes, plan.first_spike)

    def trial(self, chunk, model, plan, driven) -> None:
        """Log a trial: its estimated poses, then the driven path and the updated layers at the trial's end."""
        t, est = chunk.est_t, chunk.est
        self.log.poses(self.e0 + t, est)
        end = self.e0 + (int(t[-1]) if len(t) else int(chunk.streams.span_s() * 1e9))
        self.log.driven(end, driven)
        self.log.layers(end, model.layers)


class BagLogSink:
    """Feeds a :class:`FoxgloveLog` from ``learn-bag``: the bag's fixes as poses, each trial's plan,
    wave, driven path and the layers after it.
    """

    def __init__(self, path):
        self.path = path
        self.log: FoxgloveLog | None = None

    def bag(self, graph, data) -> None:
        """Open the log on the first bag and log its waypoints and its finite GPS fixes as poses."""
        if self.log is None:
            self.log = FoxgloveLog(graph, mcap=self.path)
        f = data.streams.fix
        ok = np.isfinite(f.x) & np.isfinite(f.y)
        if len(f):
            self.log.waypoints(int(f.t[0]))
        yaw = np.zeros(int(ok.sum()))
        self.log.poses(f.t[ok], np.column_stack([f.x[ok], f.y[ok], yaw]))

    def trial(self, model, plan, driven, legs) -> None:
        """Log a trial's plan at its first leg's start, and the driven path and layers at its last leg's end.

        Raises
        ------
        SpikenavError
            If no bag was logged before (the log is not open).
        """
        if self.log is None:
            raise SpikenavError("a trial was logged before its bag (BagLogSink.bag opens the log)")
        t0, t1 = legs[0].t0_ns, legs[-1].t1_ns
        self.log.plan(t0, plan.nodes, plan.first_spike)
        self.log.driven(t1, driven)
        self.log.layers(t1, model.layers)

    def close(self, ok: bool = True) -> None:
        """Close the log, or abort it (not finished) when ``ok`` is False."""
        if self.log is not None:
            self.log.close() if ok else self.log.abort()
