"""The extended controller compiled (homovis.controllers.extended_kernel) against its NumPy
reference (ExtendedSteering with compiled=False): the same commands, statuses, phases and
diagnostics on recorded frame sequences."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from homovis.controllers.extended import ExtendedControl
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.generated.statuses import Status
from homovis.sim.simulation import SimulationSettings, simulate

COMMAND_TOLERANCE = 1e-12  # the bound; the measured gap is printed
# the paper's starts, one where the paper's law runs away, one beside and one behind the target
STARTS = np.vstack(
    [
        starts_array(PAPER_STARTS),
        [[-10.0, -13.89, math.radians(15.0)], [-8.0, -4.0, math.radians(60.0)]],
        [[3.0, 6.0, math.radians(-10.0)]],
    ]
)
CASES = {
    "defaults": ExtendedControl(),
    "no near-goal manoeuvre, faster": ExtendedControl(near_goal=None, v_max=0.8, ell=4.0),
}


def _recorded(control: ExtendedControl) -> tuple[SimulationSettings, list]:
    settings = SimulationSettings(
        controller=control, measurement="image", sigma_px=0.5, duration_s=120.0
    )
    frames: list = []
    simulate(
        STARTS,
        settings,
        on_frame=lambda sample: frames.extend([] if sample.given is None else [sample.given]),
    )
    return settings, frames


def _with_faults(frames: list) -> list:
    """One run's measurement lost for a while, a run that starts 2 s late, and a wrong h13 of
    3000 px for a moment in another's final phase (a command beyond the bounds, saturated)."""
    faulty = []
    for k, frame in enumerate(frames):
        h13, t = frame.h13.copy(), np.array(frame.t, float, copy=True)
        if 100 <= k < 130:
            h13[0] = np.nan
        t[2] -= 2.0  # FrameRecord.started is t >= 0
        if 900 <= k < 905:
            h13[3] = 3000.0
        faulty.append(replace(frame, h13=h13, t=t))
    return faulty


def _replayed(settings: SimulationSettings, frames: list, compiled: bool) -> list:
    law = settings.controller.start(len(frames[0].h13), settings.control_context())
    law.compiled = compiled
    return [law.step(frame) for frame in frames]


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_the_compiled_controller_gives_the_references_commands_on_recorded_frames(case):
    settings, frames = _recorded(CASES[case])
    frames = _with_faults(frames)
    compiled, reference = (_replayed(settings, frames, flag) for flag in (True, False))
    gap = 0.0
    for fast, slow in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(fast.status, slow.status)
        np.testing.assert_array_equal(fast.phase, slow.phase)
        np.testing.assert_array_equal(fast.diagnostics["saturated"], slow.diagnostics["saturated"])
        np.testing.assert_allclose(
            fast.diagnostics["phi_d"], slow.diagnostics["phi_d"], rtol=1e-12, atol=0
        )
        for a, b in ((fast.v, slow.v), (fast.omega, slow.omega)):
            gap = max(gap, float(np.max(np.abs(a - b))))
    print(f"{case}: largest command gap {gap:.3g}")
    assert gap <= COMMAND_TOLERANCE, f"{case}: commands differ by {gap:.3g}"
    phases = {int(p) for command in reference for p in command.diagnostics["phase"]}
    assert phases == {0, 1, 2, 3}  # every phase, waiting included
    assert {Status.OK, Status.NON_FINITE} <= {int(s) for c in reference for s in c.status}
    saturated = np.concatenate([c.diagnostics["saturated"] for c in reference])
    assert saturated.any() and not saturated.all()
