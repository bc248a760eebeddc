"""Shared sweep fixtures: a small SPEC, its serial reference results, one real LocalCluster."""

from __future__ import annotations

import pytest

#: 4 cells (2 seeds x 2 tau) on a 7 x 7 park, all three experiments: seconds per cell.
SMALL_SPEC = """
[sweep]
experiments = ["table2", "table1", "adaptation"]
trials = [4]
seed = [0, 1]
tau = [10, 25]
grid = [7]
planners = ["swp,astar,naive"]
routes = 2
"""


@pytest.fixture(scope="session")
def small_spec():
    from spikenav.sweep import parse_spec

    return parse_spec(SMALL_SPEC)


@pytest.fixture(scope="session")
def serial_reference(small_spec, tmp_path_factory):
    """The serial run: every cell in-process, no Dask (the reference the others must equal)."""
    from spikenav.sweep import run_sweep

    out = run_sweep(small_spec, tmp_path_factory.mktemp("serial") / "sweep", scheduler="serial")
    assert len(out.cells) == 4 and not out.interrupted
    return out.to_dict()


@pytest.fixture(scope="module")
def cluster_client():
    """A real LocalCluster: 2 worker processes (with nannies), one thread each."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", env={"NUMBA_NUM_THREADS": "1"}
    )
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
