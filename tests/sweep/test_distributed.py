"""A real LocalCluster (2 worker processes): the same numbers as the serial run, whatever happens."""

from __future__ import annotations

import json
import os
import signal

import pytest

from spikenav.cli.main import main
from spikenav.paper.evaluation import PAPER_LAYERS
from spikenav.paper.exhaustive import TREE_PLANNERS, evaluate_exhaustive, synthetic_model
from spikenav.sweep import SweepStore, run_sweep

pytest.importorskip("distributed")


def worker_pids(client) -> dict:
    return client.run(os.getpid)


def test_two_workers_give_exactly_the_serial_results(cluster_client, small_spec, serial_reference, tmp_path):
    out = run_sweep(small_spec, tmp_path / "sweep", client=cluster_client)
    assert out.to_dict() == serial_reference  # exact equality, every float
    with SweepStore(tmp_path / "sweep" / "results.sqlite") as store:
        workers = {c["worker"] for c in store.cells()}
    assert workers <= {f"{os.uname().nodename}:{p}" for p in worker_pids(cluster_client).values()}
    assert len(workers) == 2  # both workers computed cells


def test_killing_a_worker_mid_sweep_still_gives_the_serial_results(
    cluster_client, small_spec, serial_reference, tmp_path
):
    before = worker_pids(cluster_client)
    killed = {}

    def kill_one(done, total, cell):
        if killed:
            return
        busy = [w for w, keys in cluster_client.processing().items() if keys]
        assert busy, "no cell in flight when the first one finished"
        killed["worker"], killed["pid"] = busy[0], before[busy[0]]
        killed["tasks"] = len(cluster_client.processing()[busy[0]])
        os.kill(killed["pid"], signal.SIGKILL)  # the worker process dies; its nanny starts a new one

    out = run_sweep(small_spec, tmp_path / "sweep", client=cluster_client, on_cell=kill_one)
    assert killed["tasks"] >= 1 and not out.interrupted
    assert out.to_dict() == serial_reference
    cluster_client.wait_for_workers(2, timeout=60)
    assert killed["pid"] not in worker_pids(cluster_client).values()


def test_interrupted_distributed_sweep_resumes_serially_running_only_missing_cells(
    cluster_client, small_spec, serial_reference, tmp_path, capsys
):
    out = tmp_path / "sweep"
    first = run_sweep(small_spec, out, client=cluster_client, stop_after=2)
    assert first.interrupted and len(first.cells) == 2
    code = main(
        [
            "sweep",
            str(out / "spec.toml"),
            "--scheduler",
            "serial",
            "--out",
            str(out),
            "--resume",
            "--json",
            "--no-report",
        ]
    )
    assert code == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(serial_reference))
    with SweepStore(out / "results.sqlite") as store:
        by_run = {}
        for c in store.cells():
            by_run.setdefault(c["run_id"], set()).add(c["key"])
        runs = store.runs()
    assert by_run[1] == set(first.ran) and len(by_run[2]) == 2 and not by_run[1] & by_run[2]
    assert runs[1]["planned"] == 2 and runs[1]["scheduler"] == "serial"


def test_exhaustive_evaluation_on_workers_is_bit_identical_to_serial(cluster_client):
    model = synthetic_model(20, seed=2)
    cm = model.costmap(PAPER_LAYERS)
    serial = evaluate_exhaustive(model.graph, cm, chunk_size=16)
    done = []
    distributed = evaluate_exhaustive(
        model.graph, cm, chunk_size=16, client=cluster_client, on_chunk=lambda k, n: done.append((k, n))
    )
    assert done[-1] == (3 * 25, 3 * 25)
    for p in TREE_PLANNERS:
        assert distributed[p] == serial[p]


def test_cli_evaluate_on_a_cluster_address_matches_serial(cluster_client, capsys):
    argv = ["evaluate", "--grid", "12", "--grid-seed", "5", "--chunk-size", "10", "--json"]
    assert main(argv + ["--scheduler", "serial"]) == 0
    serial = json.loads(capsys.readouterr().out)
    assert main(argv + ["--scheduler", cluster_client.scheduler.address]) == 0
    remote = json.loads(capsys.readouterr().out)
    assert remote.pop("_meta")["scheduler"] == cluster_client.scheduler.address
    serial.pop("_meta")
    assert remote == serial and set(serial) == set(TREE_PLANNERS)
