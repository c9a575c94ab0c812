"""The cost of recording a rendered run as MCAP (``homovis simulate --record``).

Run: ``python benchmarks/bench_recording.py``.  A 30 s rendered run of ``extended`` from
(-1 m, -10 m, 5 deg), 301 frames of 640 x 480 grey, run twice without and twice with
recording (alternating; the faster of each pair): the wall time the recording adds per frame,
the time the loop's own thread spends in the recording's calls (handing messages to the
writer thread, then waiting for it at the end), both against the run's wall time per frame
without recording; and the file's size per frame against the raw image's 307 kB.
"""

from __future__ import annotations

import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.recording import simulated
from homovis.recording.mcap_recording import Recording
from homovis.sim.simulation import SimulationSettings, simulate

START = np.array([-1.0, -10.0, np.radians(5.0)])
SETTINGS = SimulationSettings(
    controller=make_controller("extended"), measurement="rendered", duration_s=30.0
)


class _Timed(Recording):
    """A recording that adds up the time spent in its own methods."""

    spent_s = 0.0

    def _write(self, topic, t_s, message) -> None:
        began = time.perf_counter()
        super()._write(topic, t_s, message)
        _Timed.spent_s += time.perf_counter() - began

    def close(self) -> None:
        began = time.perf_counter()
        super().close()
        _Timed.spent_s += time.perf_counter() - began


def _recorded(path: Path) -> tuple[float, float]:
    """Wall time of a recorded run, and the loop thread's time in the recording [s]."""
    _Timed.spent_s = 0.0
    simulated.Recording = _Timed  # type: ignore[misc]
    try:
        began = time.perf_counter()
        simulated.record_simulation(path, START, SETTINGS)
        return time.perf_counter() - began, _Timed.spent_s
    finally:
        simulated.Recording = Recording  # type: ignore[misc]


def results() -> dict:
    frames = int(round(SETTINGS.duration_s / SETTINGS.period_s)) + 1
    plain, recorded, spent = [], [], []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.mcap"
        for _ in range(2):
            began = time.perf_counter()
            simulate(START, SETTINGS)
            plain.append(time.perf_counter() - began)
            wall, inside = _recorded(path)
            recorded.append(wall)
            spent.append(inside)
        size = path.stat().st_size
    return {
        "frames": frames,
        "run_ms": min(plain) / frames * 1e3,
        "added_ms": (min(recorded) - min(plain)) / frames * 1e3,
        "record_ms": min(spent) / frames * 1e3,
        "kb_per_frame": size / frames / 1e3,
    }


def report(measured: dict) -> str:
    return "\n".join(
        [
            "# Recording a rendered run as MCAP",
            "",
            f"machine: {platform.machine()}, {platform.processor() or 'cpu'}",
            "| per frame | value | ratio |",
            "|---|---|---|",
            f"| the run without recording (render + tracker + control) | "
            f"{measured['run_ms']:.1f} ms | 1 |",
            f"| wall time the recording adds | {measured['added_ms']:.2f} ms | "
            f"{measured['added_ms'] / measured['run_ms']:.3f} |",
            f"| the loop thread's time in the recording's calls | {measured['record_ms']:.2f} ms | "
            f"{measured['record_ms'] / measured['run_ms']:.3f} |",
            f"| file size | {measured['kb_per_frame']:.0f} kB | "
            f"{measured['kb_per_frame'] / 307.2:.2f} of the raw image |",
        ]
    )


def main() -> None:
    """Print the table (module docstring)."""
    print(report(results()))


if __name__ == "__main__":
    main()
