"""The paper's law compiled (homovis.controllers.paper_law_kernel) against its NumPy reference
(DesiredTrajectories and Controller.command): the same commands, statuses, phases and desired
outputs on recorded frame sequences, for every law and trajectory option."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from homovis.controllers import paper_law_kernel
from homovis.controllers.paper_law import Controller
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.generated.phase_logic import PHASES
from homovis.generated.statuses import Status
from homovis.sim.simulation import SimulationSettings, simulate

# 1e-12 is the bound on the commands; the measured gap is printed by the test.
COMMAND_TOLERANCE = 1e-12
CASES = {
    "published": {},
    "rederived": {"controller": Controller(law="rederived")},
    "offset camera": {
        "controller": Controller(law="rederived", camera_offset=(0.3, -0.05)),
        "camera_offset": (0.3, -0.05),
    },
    "g_t current, filtered rate": {
        "trajectory": TrajectoryOptions(g_t_source="current", phi_t_rate="filtered"),
    },
    "finite-difference rate": {"trajectory": TrajectoryOptions(phi_t_rate="finite_difference")},
    # |phi_t(T1)| of the five runs with the faults below: 20, 23, 6.6, 19, 19 deg; the
    # fallback holds for the third (below 8.6 deg)
    "phase-2 fallback for one run": {"trajectory": TrajectoryOptions(phi_t_min_rad=0.15)},
    "saturated, stops at the target": {
        "controller": Controller(v_max=0.3, omega_max=0.2),
        "target_tolerance": (2.0, 0.01),
    },
}


def _recorded(changes: dict) -> tuple[SimulationSettings, list]:
    """The frames the law was given over noisy image runs from the paper's three starts and
    the Fig. 4 one (90 s: all three phases)."""
    settings = replace(
        SimulationSettings(measurement="image", sigma_px=0.5, duration_s=90.0), **changes
    )
    frames: list = []
    starts = np.vstack([starts_array(PAPER_STARTS), [[-5.0, -15.0, np.radians(5.0)]]])
    simulate(
        starts,
        settings,
        on_frame=lambda sample: frames.extend([] if sample.given is None else [sample.given]),
    )
    return settings, frames


def _with_faults(frames: list) -> list:
    """The frames with one run's measurement lost for a while, det L = 0 (h33 = 0, phi = 0) on
    another and a run that starts 2 s late (negative times)."""
    faulty = []
    for k, frame in enumerate(frames):
        h13, h33, phi = frame.h13.copy(), frame.h33.copy(), frame.phi.copy()
        t = np.array(frame.t, float, copy=True)
        if 100 <= k < 130:
            h13[0] = np.nan
        if 300 <= k < 305:
            h33[1], phi[1] = 0.0, 0.0
        t[2] = t[2] - 2.0
        faulty.append(replace(frame, h13=h13, h33=h33, phi=phi, t=t))
    return faulty


def _replayed(settings: SimulationSettings, frames: list, compiled: bool) -> list:
    law = settings.controller.start(len(frames[0].h13), settings.control_context())
    law.compiled = compiled
    return [law.step(frame) for frame in frames]


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_the_compiled_law_gives_the_references_commands_on_recorded_frames(case):
    settings, frames = _recorded(CASES[case])
    frames = _with_faults(frames)
    compiled, reference = (_replayed(settings, frames, flag) for flag in (True, False))
    gap = 0.0
    for fast, slow in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(fast.status, slow.status)
        np.testing.assert_array_equal(fast.phase, slow.phase)
        for a, b in ((fast.v, slow.v), (fast.omega, slow.omega)):
            gap = max(gap, float(np.max(np.abs(a - b))))
        for name in ("h13_d", "h33_d"):
            np.testing.assert_allclose(fast.desired[name], slow.desired[name], rtol=1e-12, atol=0)
    print(f"{case}: largest command gap {gap:.3g}")
    assert gap <= COMMAND_TOLERANCE, f"{case}: commands differ by {gap:.3g}"
    phases = {int(p) for command in reference for p in command.phase}
    statuses = {int(s) for command in reference for s in command.status}
    assert phases == {0, 1, 2, 3}  # the sequence exercises every phase
    assert {Status.OK, Status.NON_FINITE} <= statuses
    if "offset" not in case:  # h33 = 0, phi = 0 is no singularity of the offset model's L
        assert Status.SINGULAR in statuses
    if case == "saturated, stops at the target":
        assert Status.TARGET_REACHED in statuses


def test_the_kernel_refuses_a_phase_table_it_does_not_implement(monkeypatch):
    paper_law_kernel.check_phases()  # the generated table is the implemented one
    changed = (PHASES[0]._replace(until="T2"), *PHASES[1:])
    monkeypatch.setattr(paper_law_kernel, "PHASES", changed)
    with pytest.raises(RuntimeError, match="derivation/phases.py changed"):
        paper_law_kernel.check_phases()


def test_a_law_the_kernel_does_not_know_runs_on_the_reference(monkeypatch):
    from homovis import generated
    from homovis.controllers import paper_law

    monkeypatch.setitem(paper_law.CONTROL_LAWS, "added", generated.rigid)
    settings, frames = _recorded({"controller": Controller(law="rederived"), "duration_s": 20.0})
    added = Controller(law="added").start(5, settings.control_context())
    known = settings.controller.start(5, settings.control_context())
    assert not added.compiled and known.compiled
    for frame in frames:
        np.testing.assert_array_equal(added.step(frame).v, known.step(frame).v)
