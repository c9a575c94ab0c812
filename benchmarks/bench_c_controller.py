"""The generated C controller call (ns) next to the Python ones, measured in one run.

Run: ``python benchmarks/bench_c_controller.py``.  Compiles ``benchmarks/c/bench_command.c``
with the system C compiler (-O2) against ``homovis/generated/c``; the Python side calls
the same law (eq. 9 with the singularity guard) on the same scalar inputs.
"""

from __future__ import annotations

import math
import platform
import statistics
import timeit
from pathlib import Path

from c_timing import ns_per_call

from homovis import generated
from homovis.controllers.paper_law import Controller

ROOT = Path(__file__).resolve().parent.parent
CALLS = 10_000_000


def c_ns_per_call(rigid: int) -> float:
    return ns_per_call("bench_command", str(CALLS), str(rigid))


def python_ns_per_call(function, number: int = 200_000) -> float:
    return statistics.median(timeit.repeat(function, number=number, repeat=5)) / number * 1e9


def main() -> None:
    args = (120.0, 1.1, 0.1, 0.8, 0.02)
    print(
        f"# C controller benchmark\n\n{platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}; {CALLS:,} C calls per timing, medians of 5\n"
    )
    print(
        "| law | C homovis_command | Python generated parts (math) + divide "
        "| Python Controller.command (NumPy) |"
    )
    print("|---|---|---|---|")
    for law, module in (("published", generated.printed), ("rederived", generated.rigid)):
        parts = module.control_law_parts
        controller = Controller(law=law)

        def python_math(parts=parts):
            det_l, v_scaled, omega_scaled = parts(*args, 600.0, -0.69, 15.0, xp=math)
            return v_scaled / det_l, omega_scaled / det_l

        c = c_ns_per_call(int(law == "rederived"))
        scalar = python_ns_per_call(python_math)
        guarded = python_ns_per_call(
            lambda controller=controller: controller.command(*args), 20_000
        )
        print(
            f"| {law} | {c:.1f} ns | {scalar:.0f} ns ({scalar / c:.0f}x) "
            f"| {guarded:.0f} ns ({guarded / c:.0f}x) |"
        )


if __name__ == "__main__":
    main()
