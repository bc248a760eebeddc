"""Scheduler names and addresses, Dask as an optional dependency, a LocalCluster started on demand."""

from __future__ import annotations

import json
import sys

import pytest

from spikenav.cli.main import main
from spikenav.sweep.scheduler import SchedulerError, check_scheduler, open_client, require_distributed


@pytest.mark.parametrize("name", ["serial", "local", "tcp://10.0.0.5:8786", "scheduler-host:8786", "tls://a.b:1"])
def test_good_schedulers(name):
    assert check_scheduler(name) == name


@pytest.mark.parametrize("name", ["", "threads", "tcp://", "tcp://host name:1", "http://x:1"])
def test_bad_schedulers_are_one_line_errors(name):
    with pytest.raises(SchedulerError, match="serial, local or a cluster address"):
        check_scheduler(name)


def test_workers_must_be_positive():
    with pytest.raises(SchedulerError, match="--workers"):
        check_scheduler("local", 0)


def test_missing_dask_names_the_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(SchedulerError, match=r"pip install 'spikenav\[dask\]'"):
        require_distributed()
    with pytest.raises(SchedulerError):
        with open_client("local", 1):
            pass
    with open_client("serial") as client:  # serial never needs Dask
        assert client is None


def test_unreachable_cluster_is_a_one_line_error():
    pytest.importorskip("distributed")
    with pytest.raises(SchedulerError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9") as info:
        with open_client("tcp://127.0.0.1:9", timeout_s=0.5):
            pass
    assert "\n" not in str(info.value)


def test_local_cluster_started_by_the_cli_matches_serial(capsys):
    pytest.importorskip("distributed")
    argv = ["evaluate", "--grid", "9", "--planners", "swp,dijkstra", "--json"]
    assert main(argv + ["--scheduler", "serial"]) == 0
    serial = json.loads(capsys.readouterr().out)
    assert main(argv + ["--scheduler", "local", "--workers", "1"]) == 0
    local = json.loads(capsys.readouterr().out)
    serial.pop("_meta"), local.pop("_meta")
    assert local == serial
