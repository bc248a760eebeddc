"""``spikenav bench``: the performance suite (SWP against its peers, in the same run).

Modules: :mod:`.timing` (clock, statistics, machine description), :mod:`.grids` (generated
8-connected cost grids shared by every planner of a case), :mod:`.peers` (optional
third-party planners, each may be missing), :mod:`.kernels` (compiled all-pairs evaluation),
:mod:`.cases` (one function per case) and :mod:`.runner` (table, JSON, figure).
"""

from spikenav.bench.runner import CASES, run_suite

__all__ = ["CASES", "run_suite"]
