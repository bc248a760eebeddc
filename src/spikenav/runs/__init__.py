"""A run's state on disk: the run folder, its trial store, and what a run records.

* :mod:`spikenav.runs.folder`: the run folder (``config.json``, ``truth.npz``, checkpoints), made
  and resumed safely (:func:`~spikenav.runs.folder.open_run_folder`, the lock,
  :func:`write_run_config`);
* :class:`TrialStore` (:mod:`spikenav.runs.trialstore`): the append-only SQLite store of trials;
* :class:`Recording` (:mod:`spikenav.runs.recording`): a training run's ROS bag and Foxglove MCAP
  log, opened when training starts.
"""

from spikenav.runs.folder import RunError, write_run_config
from spikenav.runs.recording import Recording
from spikenav.runs.trialstore import TrialStore, TrialStoreError

__all__ = ["Recording", "RunError", "TrialStore", "TrialStoreError", "write_run_config"]
