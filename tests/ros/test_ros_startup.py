"""The simulator and the node started together, as a launch file starts them.

The node must not read the wall clock as robot time when it comes up before the simulator has
set ``/use_sim_time``: it waits for ``/clock`` and for the first message of every stream it
needs, and says which one is missing when one never comes.
"""

from __future__ import annotations

import pytest

from .helpers import LOW_RATES, T_RUN, integrity, start_node, store_rows


def _together(master, spawn, park, tmp_path, k: int, *node_args):
    sim = spawn(["ros", "sim", "--seed", "0", "--realtime", "4", *LOW_RATES], master.env(), f"sim{k}_")
    node = start_node(
        master, spawn, park, tmp_path / f"run{k}", "--trials", "1", "--json", *node_args, name=f"node{k}_"
    )
    return sim, node


@pytest.mark.parametrize("drive", ["cmd_vel", "move_base"])
def test_sim_and_node_started_together_at_four_times_real_time(master, spawn, park, tmp_path, drive):
    for k in range(3):
        sim, node = _together(master, spawn, park, tmp_path, k, "--drive", drive)
        assert node.wait(T_RUN) == 0, node.stderr()
        assert "robot time" not in node.stderr()
        run = tmp_path / f"run{k}"
        assert [r["trial"] for r in store_rows(run)] == [1] and integrity(run) == "ok"
        assert all(r["sim_time_s"] < 3600 for r in store_rows(run))  # sim seconds, not the wall clock's
        sim.kill()


def test_no_clock_within_the_wait_is_one_line(master, spawn, park, tmp_path):
    """``/use_sim_time`` set but nothing publishes ``/clock``: one line naming it, exit 2."""
    import xmlrpc.client

    xmlrpc.client.ServerProxy(master.uri).setParam("/test", "/use_sim_time", True)
    node = start_node(master, spawn, park, tmp_path / "run", "--trials", "1", "--wait", "3")
    assert node.wait(60) == 2
    line = node.stderr().strip()
    assert len(line.splitlines()) == 1 and "/clock" in line, line
