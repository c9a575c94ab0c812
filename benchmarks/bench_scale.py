"""The region-of-attraction study at scale on local Dask clusters: time per start, peak memory.

Run: ``python benchmarks/bench_scale.py [--largest-exact 100000] [--largest-image 10000]``
(about 20 minutes with the defaults; needs ``homovis[dask]``).  The paper's law from random
starts in the grid's box (x in [-10, 10] m, z in [-25, -5] m, phi in [-30, 30] deg, seed 0),
100 s each; exact measurements, and images with sigma = 0.5 px.  Every grid size runs in
chunks of ``attraction.DEFAULT_CHUNK_STARTS`` starts (exact) or 200 (image) on a fresh
``LocalCluster`` of 1 and of 2 worker processes; peak memory is the largest peak resident
set of any worker (``getrusage``), read after the grid, and the client's own peak.
"""

from __future__ import annotations

import argparse
import platform
import resource
import time

import numpy as np

from homovis.experiments.attraction import DEFAULT_CHUNK_STARTS, attraction_in_chunks

IMAGE_CHUNK_STARTS = 200
MEMORY_TARGET_GIB = 2.0


def random_starts(count: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.column_stack(
        [
            rng.uniform(-10.0, 10.0, count),
            rng.uniform(-25.0, -5.0, count),
            np.radians(rng.uniform(-30.0, 30.0, count)),
        ]
    )


def peak_rss_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux


def run_grid(workers: int, count: int, measurement: str) -> dict:
    """One grid on a fresh cluster: wall time, converged fraction, peak memory."""
    from dask.distributed import Client, LocalCluster

    sigma, chunk = (
        (0.0, DEFAULT_CHUNK_STARTS) if measurement == "exact" else (0.5, IMAGE_CHUNK_STARTS)
    )
    starts = random_starts(count)
    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        client.run(lambda: __import__("homovis.sim.simulation"))  # imports (and kernels) loaded
        began = time.perf_counter()
        result = attraction_in_chunks(starts, "published", measurement, sigma, chunk, client)
        elapsed = time.perf_counter() - began
        worker_peaks = client.run(peak_rss_gib)
    return {
        "workers": workers,
        "measurement": measurement,
        "starts": count,
        "chunk": chunk,
        "wall_s": elapsed,
        "per_start_ms": 1e3 * elapsed / count,
        "converged": float(result.converged[result.in_view].mean()),
        "worker_peak_gib": max(worker_peaks.values()),
    }


def sizes(largest: int) -> list[int]:
    return [largest // 100, largest // 10, largest]


def results(largest_exact: int = 100_000, largest_image: int = 10_000) -> dict:
    """Every grid size with 1 and 2 workers, and the client's own peak memory."""
    rows = [
        run_grid(workers, count, measurement)
        for workers in (1, 2)
        for measurement, largest in (("exact", largest_exact), ("image", largest_image))
        for count in sizes(largest)
    ]
    return {"rows": rows, "client_peak_gib": peak_rss_gib()}


def largest_exact_grid(measured: dict, workers: int) -> dict:
    """The row of the largest exact grid on ``workers`` workers."""
    rows = [r for r in measured["rows"] if r["measurement"] == "exact" and r["workers"] == workers]
    return max(rows, key=lambda row: row["starts"])


def worst_peak_gib(measured: dict) -> float:
    return max(row["worker_peak_gib"] for row in measured["rows"])


def report(measured: dict) -> str:
    rows = measured["rows"]
    lines = [
        "# Scale benchmark",
        "",
        f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
        "the paper's law, 100 s runs, random starts in the grid's box; local Dask clusters "
        "(processes, 1 thread each)",
        "",
        "| workers | measurement | starts | chunk | wall time | per start | per start vs the "
        "smallest grid | converged (in view) | peak memory of a worker |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        smallest = next(
            r
            for r in rows
            if (r["workers"], r["measurement"]) == (row["workers"], row["measurement"])
        )
        lines.append(
            f"| {row['workers']} | {row['measurement']} | {row['starts']:,} | {row['chunk']} | "
            f"{row['wall_s']:.1f} s | {row['per_start_ms']:.2f} ms | "
            f"{row['per_start_ms'] / smallest['per_start_ms']:.2f} | {row['converged']:.1%} | "
            f"{row['worker_peak_gib']:.2f} GiB |"
        )
    worst = worst_peak_gib(measured)
    verdict = "met" if worst <= MEMORY_TARGET_GIB else "missed"
    lines += [
        "",
        f"Largest peak of any worker: {worst:.2f} GiB (target <= {MEMORY_TARGET_GIB:g} GiB: "
        f"{verdict}); the client's own peak: {measured['client_peak_gib']:.2f} GiB.",
    ]
    for measurement in ("exact", "image"):
        one, two = (
            [r for r in rows if (r["workers"], r["measurement"]) == (w, measurement)][-1]
            for w in (1, 2)
        )
        lines.append(
            f"Largest {measurement} grid ({one['starts']:,} starts): 2 workers "
            f"{one['wall_s'] / two['wall_s']:.2f}x faster than 1."
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--largest-exact", type=int, default=100_000)
    parser.add_argument("--largest-image", type=int, default=10_000)
    arguments = parser.parse_args()
    print(report(results(arguments.largest_exact, arguments.largest_image)))


if __name__ == "__main__":
    main()
