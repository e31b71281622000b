"""Ray with more than one node: a two-node cluster on this machine (``ray.cluster_utils.Cluster``:
a head and a worker node, each its own raylet with one CPU, on this machine's address: Ray maps a
loopback address given to ``ray.init`` to that one, so a cluster bound to 127.0.0.1 cannot be joined), reached by address as
``js10 bench --ray --address`` and ``js10 sweep --address`` reach a real one.

What it shows: ``ray_map``'s tasks run on both nodes at once; ``js10 bench --ray --address`` over
the cluster gives the serial run's records to the bit. Skipped without the ``ray`` extra.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ray = pytest.importorskip("ray")
cluster_utils = pytest.importorskip("ray.cluster_utils")


@pytest.fixture(scope="module")
def two_nodes() -> Iterator[Any]:
    """A head node and one worker node, one CPU each; nothing connected to it from this process."""
    if ray.is_initialized():
        ray.shutdown()
    cluster = cluster_utils.Cluster(initialize_head=True, connect=False, head_node_args={"num_cpus": 1})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        yield cluster
    finally:
        if ray.is_initialized():
            ray.shutdown()
        cluster.shutdown()


def _node_after_a_pause(seconds: float) -> str:
    """The id of the node this task ran on, after holding its CPU ``seconds``."""
    time.sleep(seconds)
    return ray.get_runtime_context().get_node_id()


def test_ray_map_runs_tasks_on_both_nodes(two_nodes: Any) -> None:
    """Two one-CPU tasks at once on two one-CPU nodes: each node runs one."""
    from js10_env.sweep import ray_map, ray_session

    with ray_session(two_nodes.address) as session:
        assert sum(1 for node in session.nodes() if node["Alive"]) == 2
        nodes: dict[int, str] = {}
        ray_map(_node_after_a_pause, [(3.0,), (3.0,)], lambda i, node: nodes.__setitem__(i, node))
    assert sorted(nodes) == [0, 1] and len(set(nodes.values())) == 2


def test_bench_over_the_cluster_equals_the_serial_run_to_the_bit(two_nodes: Any, tmp_path: Path) -> None:
    from js10_env.bench import run_bench

    common = {"episodes": 2, "only": ["singular-plain", "singular-dissipation"], "plots": False, "learned": False}
    serial = run_bench(out=tmp_path / "serial", **common)
    on_cluster = run_bench(out=tmp_path / "cluster", use_ray=True, ray_address=two_nodes.address, **common)
    assert not ray.is_initialized()  # the bench disconnected from the cluster it was given, and left it running
    assert [r.policy for r in on_cluster] == [r.policy for r in serial]
    for a, b in zip(serial, on_cluster, strict=True):
        assert json.dumps(a.metrics) == json.dumps(b.metrics) and json.dumps(a.per_episode) == json.dumps(b.per_episode)
