"""troupe-study on Ray: a local Ray, and two nodes on one machine without a shared folder, one of them lost.

Both give the files of the local process pool, byte for byte.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from troupe_baselines.study import Study

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow

COMPARED = ["results/evaluations.csv", "report/max_returns.csv", "report/average_returns.csv", "reevaluation.json"]


def small(**extra) -> Study:
    return Study(
        name="ray",
        tasks=["lbf/8x8-2p-3f-v0"],
        algorithms=["vdn", "ia2c"],
        seeds=[0, 1],
        budget={"off_policy": 1500, "on_policy": 3000},
        evaluation={"evaluations": 3, "episodes": 3},
        checkpoints=5,
        configs={"vdn": {"small": {"batch_size": 8, "buffer_size": 200}}, "ia2c": {"two": {"n_envs": 2}}},
        reevaluation={"episodes": 4},
        report={"bootstrap": 20},
        **extra,
    )


def test_ray_gives_the_files_of_the_local_pool(tmp_path):
    """One test (pytest-xdist would otherwise train the local reference once per worker)."""
    local = tmp_path / "local"
    small().run(local, workers=2)
    a_local_ray_gives_the_local_pools_files(local, tmp_path / "ray")
    two_nodes_without_a_shared_folder_and_a_lost_node(local, tmp_path / "cluster")


def test_ray_trains_seed_groups_as_the_local_pool(tmp_path):
    """A unit of two seeds, its two run folders mirrored to the driver's node."""
    local = tmp_path / "local"
    small(seed_groups=True).run(local, workers=2)
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        small(seed_groups=True).run(tmp_path / "ray", backend="ray")
    finally:
        ray.shutdown()
    same_files(tmp_path / "ray", local)
    for seed in (0, 1):
        info = json.loads((tmp_path / "ray" / f"runs/lbf_8x8-2p-3f-v0/ia2c/two/seed{seed}/run.json").read_text())
        assert info["finished"] and info["seed_group"]["seeds"] == [0, 1]


def same_files(out: Path, reference: Path) -> None:
    for name in COMPARED:
        assert (out / name).read_bytes() == (reference / name).read_bytes(), name


def a_local_ray_gives_the_local_pools_files(local: Path, out: Path) -> None:
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        small().run(out, backend="ray")
    finally:
        ray.shutdown()
    same_files(out, local)
    runs = json.loads((out / "state.json").read_text())["runs"]
    assert len(runs) == 4 and all(r["status"] == "done" and r["node"] for r in runs.values())


def two_nodes_without_a_shared_folder_and_a_lost_node(local: Path, out: Path) -> None:
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})  # the driver's node trains nothing
    worker = cluster.add_node(num_cpus=2)
    ray.init(address=cluster.address)
    errors: list[BaseException] = []

    def drive() -> None:
        try:
            small().run(out, backend="ray")
        except BaseException as err:  # seen by the test below
            errors.append(err)

    try:
        head = ray.get_runtime_context().get_node_id()
        driver = threading.Thread(target=drive)
        driver.start()
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not list(out.glob("runs/*/*/*/seed*/checkpoints/last.zip")):
            time.sleep(0.05)  # the sink writes a run's checkpoints into the study folder
        cluster.remove_node(worker)  # lost, with the runs it was training
        cluster.add_node(num_cpus=2)
        driver.join(timeout=600)
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert not errors and not driver.is_alive()
    same_files(out, local)
    runs = json.loads((out / "state.json").read_text())["runs"]
    assert all(r["status"] == "done" and r["node"] != head for r in runs.values())
    assert any(r["fetched"] for r in runs.values())  # a rescheduled run resumed from the driver's copy
