"""Recording a training run: a bag of the robot's messages, an MCAP log for Foxglove, a live server.

:class:`Recording` is handed to :func:`spikenav.learning.agent.train` (``record=``): it attaches a
:class:`~spikenav.worlds.park.recorder.StreamRecorder` to the world before the robot is first placed,
saves the starting model (``RUN/start_model.npz``, so ``learn-bag`` can start where the run
started), observes each trial, and at the end writes the bag (:mod:`spikenav.formats.bags.write`).
The MCAP log and the live server (:mod:`spikenav.formats.foxglove.log`) receive each trial as it ends.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from spikenav.core.errors import SpikenavError

if TYPE_CHECKING:  # imported where they are used: rosbags and the Foxglove SDK are optional
    from spikenav.formats.bags.write import DriveBag
    from spikenav.formats.foxglove.log import FoxgloveLog
    from spikenav.formats.foxglove.sinks import TrainLogSink
    from spikenav.worlds.park.recorder import StreamRecorder


class Recording:
    """What to record (any of ``bag``, ``mcap``, ``live``).

    Parameters
    ----------
    bag : path of the bag to write (``.bag``: ROS 1; else a ROS 2 bag directory)
    bag_format : ``ros1``, ``sqlite3`` or ``mcap`` (default from the name)
    mcap : path of a Foxglove MCAP log
    live : serve the Foxglove WebSocket on 127.0.0.1 while training
    port : the WebSocket port (0: any free one)

    Raises
    ------
    SpikenavError
        A bag or MCAP file that exists already.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.runs import Recording
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> Recording(bag=d / "drive.bag").bag_format, Recording(bag=d / "drive_ros2", bag_format="mcap").bag_format
    ('ros1', 'mcap')
    """

    def __init__(self, bag=None, bag_format=None, mcap=None, live: bool = False, port: int = 8765):
        from spikenav.formats.bags.write import guess_format

        self.bag = Path(bag) if bag else None
        self.bag_format = guess_format(self.bag, bag_format) if self.bag else None
        self.mcap, self.live, self.port = (Path(mcap) if mcap else None), bool(live), int(port)
        for p in (self.bag, self.mcap):
            if p is not None and p.exists():
                raise SpikenavError(f"{p} exists; choose another file name")
        self.recorder: StreamRecorder | None = None
        self.log: TrainLogSink | None = None
        self.foxglove: FoxgloveLog | None = None
        self.drive_bag: DriveBag | None = None
        self.bag_info: dict = {}
        self.start_model = None

    def start(self, run: Path, world, model, calibration) -> None:
        """Attach to a fresh run's world (before its first reset)."""
        from spikenav.worlds.park.recorder import StreamRecorder

        self.world, self.calibration = world, calibration
        self.start_model = model.save(Path(run) / "start_model.npz")
        self.recorder = StreamRecorder(world)
        world.recorder = self.recorder
        self.drive_bag = None
        if self.bag is not None:
            from spikenav.formats.bags.write import DriveBag

            self.drive_bag = DriveBag(
                self.bag, world.graph, world.config, calibration, fmt=self.bag_format, robot_config=world.robot_config
            ).__enter__()
        if self.mcap is not None or self.live:
            from spikenav.formats.bags.write import EPOCH_NS
            from spikenav.formats.foxglove.log import FoxgloveLog
            from spikenav.formats.foxglove.sinks import TrainLogSink

            self.foxglove = FoxgloveLog(world.graph, mcap=self.mcap, live=self.live, port=self.port)
            self.log = TrainLogSink(self.foxglove, EPOCH_NS)
            self.log.start(model)
            if self.foxglove.port:
                import sys

                print(f"Foxglove live: ws://127.0.0.1:{self.foxglove.port} (open it in Foxglove)", file=sys.stderr)

    def sinks(self) -> list:
        """Observers for the agent's trials."""
        return [self]

    def _recorder(self) -> StreamRecorder:
        if self.recorder is None:
            raise SpikenavError("the recording was not started (Recording.start attaches it to the world)")
        return self.recorder

    def plan(self, trial: int, plan) -> None:
        """Record trial ``trial``'s plan in the bag recorder and the Foxglove log."""
        recorder = self._recorder()
        recorder.plan(plan.nodes)
        if self.log is not None:
            self.log.plan(recorder.clock_ns, plan)

    def trial(self, model, plan, driven, drive) -> None:
        """Write the trial's recorded streams to the drive bag and the trial to the Foxglove log."""
        # trial by trial into the bag and the log, so a long run is not held in memory
        chunk = self._recorder().drain()
        if self.drive_bag is not None:
            self.drive_bag.write(chunk)
        if self.log is not None:
            self.log.trial(chunk, model, plan, driven)

    def finish(self, world) -> None:
        """Complete the bag (renamed into place) and close the log."""
        world.recorder = None
        if self.drive_bag is not None:
            self.drive_bag.write(self._recorder().drain())
            self.drive_bag.__exit__(None, None, None)
            self.bag_info = self.drive_bag.info()
            self.drive_bag = None
        self.close()

    def close(self, ok: bool = True) -> None:
        """Stop the live server and close the MCAP log; after an error (``ok`` false) drop the
        unfinished bag and log (their temporary files are removed).
        """
        if self.drive_bag is not None:
            err = SpikenavError("recording aborted")
            self.drive_bag.__exit__(SpikenavError, err, None)
            self.drive_bag = None
        if self.log is not None and self.foxglove is not None:
            self.foxglove.close() if ok else self.foxglove.abort()
            self.log = None
