r"""Parameter sweeps: a TOML SPEC of axes and experiments, one task per cell, serial or on Dask.

>>> from spikenav.sweep import parse_spec
>>> spec = parse_spec('[sweep]\nexperiments = ["table2"]\nseed = [0, 1]\ntau = [10, 25]')
>>> [c.params for c in spec.cells()][:2]
[{'seed': 0, 'tau': 10.0}, {'seed': 0, 'tau': 25.0}]
"""

from spikenav.sweep.runner import SweepError, SweepOutcome, run_sweep
from spikenav.sweep.scheduler import SchedulerError, open_client
from spikenav.sweep.spec import Cell, SpecError, SweepSpec, load_spec, parse_spec
from spikenav.sweep.store import SweepStore, SweepStoreError

__all__ = [
    "Cell",
    "SchedulerError",
    "SpecError",
    "SweepError",
    "SweepOutcome",
    "SweepSpec",
    "SweepStore",
    "SweepStoreError",
    "load_spec",
    "open_client",
    "parse_spec",
    "run_sweep",
]
