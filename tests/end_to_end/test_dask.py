"""Sweeps on a real Dask cluster: the same results as locally, and a dying worker loses nothing."""

from __future__ import annotations

import os
import signal
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import replace

import pytest

from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.simulation import SimulationSettings
from homovis.sim.sweeps import SweepPoint, run_sweep

# module-scoped fixtures: keep this file on one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_dask")

distributed = pytest.importorskip("dask.distributed")


class InProcess:
    """The local reference: every point run here, in order."""

    def submit(self, function, *args):
        future = Future()
        future.set_result(function(*args))
        return future


def points(count: int, duration_s: float) -> list[SweepPoint]:
    base = SimulationSettings(sigma_px=0.3, duration_s=duration_s)
    return [
        SweepPoint(
            "noise",
            "sigma_px",
            0.1 * (k + 1),
            replace(base, sigma_px=0.1 * (k + 1)),
            FIG4_START,
            seeds=2,
        )
        for k in range(count)
    ]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with distributed.Client(cluster) as connected:
        yield connected
    cluster.close()


def _numbers(summaries) -> list[tuple]:
    return [
        (s.point.value, s.median_position_m, tuple(r["seed"] for r in s.runs)) for s in summaries
    ]


def test_a_sweep_on_the_cluster_equals_the_local_sweep(client):
    sweep = points(4, 5.0)
    on_cluster = run_sweep(sweep, client, progress=False)
    assert _numbers(on_cluster) == _numbers(run_sweep(sweep, InProcess(), progress=False))
    assert len(client.scheduler_info()["workers"]) == 2


def test_a_worker_dying_mid_sweep_loses_and_duplicates_no_point(client):
    sweep = points(8, 20.0)
    with ThreadPoolExecutor(max_workers=1) as background:
        pending = background.submit(run_sweep, sweep, client, False)
        deadline = time.monotonic() + 60
        while not any(client.processing().values()) and time.monotonic() < deadline:
            time.sleep(0.05)
        busy = next(address for address, keys in client.processing().items() if keys)
        os.kill(client.run(os.getpid)[busy], signal.SIGKILL)  # that worker's process dies
        summaries = pending.result(timeout=300)
    assert busy not in client.scheduler_info()["workers"]  # it did die (the nanny restarts it)
    assert [s.point for s in summaries] == sweep  # every point, once, in order
    assert _numbers(summaries) == _numbers(run_sweep(sweep, InProcess(), progress=False))


def test_the_cli_connects_to_a_scheduler_by_address(client):
    from homovis.cli.main import _executor

    sweep = points(2, 5.0)
    with _executor(client.scheduler.address) as remote:
        assert isinstance(remote, distributed.Client)
        on_cluster = run_sweep(sweep, remote, progress=False)
    assert _numbers(on_cluster) == _numbers(run_sweep(sweep, InProcess(), progress=False))
