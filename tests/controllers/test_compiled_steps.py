"""The compiled controller steps (homovis.controllers.paper_law_kernel, extended_kernel,
epipolar_kernel, pose_regulation_kernel, extended_car_kernel) against their NumPy references
(``compiled=False``): the same commands, statuses, phases, desired outputs and diagnostics on
recorded frame sequences, for every law and option of the paper's controller and for the other
compiled controllers."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from homovis import generated
from homovis.controllers import paper_law, paper_law_kernel
from homovis.controllers.epipolar import EpipolarControl
from homovis.controllers.extended import ExtendedControl
from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.paper_law import Controller
from homovis.controllers.pose_regulation import PoseRegulator
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.experiments.car import CARS, NOISY_CHECK
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.generated.phase_logic import PHASES
from homovis.generated.statuses import Status
from homovis.sim.simulation import SimulationSettings, frames_given

# 1e-12 is the bound on the commands; the measured gap is printed by the tests.
COMMAND_TOLERANCE = 1e-12
PAPER_CASES = {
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
PAPER_STARTS_AND_FIG4 = np.vstack([starts_array(PAPER_STARTS), [[-5.0, -15.0, math.radians(5)]]])
# the paper's starts, one where the paper's law runs away, one beside and one behind the target
WIDE_STARTS = np.vstack(
    [
        starts_array(PAPER_STARTS),
        [[-10.0, -13.89, math.radians(15.0)], [-8.0, -4.0, math.radians(60.0)]],
        [[3.0, 6.0, math.radians(-10.0)]],
    ]
)
OTHER_CASES = {
    "extended": ExtendedControl(),
    "extended, no near-goal manoeuvre, faster": ExtendedControl(near_goal=None, v_max=0.8, ell=4.0),
    "extended, offset camera": ExtendedControl(),  # the offset-aware laws (OFFSET_CASES)
    "epipolar": EpipolarControl(),
    "epipolar, no near-goal manoeuvre": EpipolarControl(near_goal=None),
    "decomposition": PoseRegulator(),
    "pose-oracle, no near-goal manoeuvre": PoseRegulator(source="oracle", near_goal=None),
}

OFFSET_CASES = {"extended, offset camera": (0.3, 0.1)}  # the world's (forward, lateral) [m]


def _with_faults(frames: list, singular_at: int | None = None, wrong_h13_at: int | None = None):
    """The frames with run 0's measurement lost (NaN) for 3 s, run 2 starting 2 s late, and
    optionally
    det L = 0 (h33 = 0, phi = 0) on run 1 or a wrong h13 of 3000 px on run 3 for 5 frames."""
    faulty = []
    for k, frame in enumerate(frames):
        h13, h33, phi = frame.h13.copy(), frame.h33.copy(), frame.phi.copy()
        phi_t, t, H = frame.phi_t.copy(), np.array(frame.t, float, copy=True), frame.H.copy()
        if 100 <= k < 130:
            h13[0] = h33[0] = phi[0] = phi_t[0] = np.nan
            H[0] = np.nan
        if singular_at is not None and singular_at <= k < singular_at + 5:
            h33[1], phi[1] = 0.0, 0.0
        if wrong_h13_at is not None and wrong_h13_at <= k < wrong_h13_at + 5:
            h13[3] = 3000.0
        t[2] -= 2.0  # FrameRecord.started is t >= 0
        faulty.append(replace(frame, h13=h13, h33=h33, phi=phi, phi_t=phi_t, t=t, H=H))
    return faulty


def _replayed(settings: SimulationSettings, frames: list, compiled: bool) -> list:
    law = settings.controller.start(len(frames[0].h13), settings.control_context())
    law.compiled = compiled
    return [law.step(frame) for frame in frames]


def _largest_gap(compiled: list, reference: list) -> float:
    """The largest |v| or |omega| difference; statuses, phases, desired outputs and
    diagnostics must be equal (floats to 1e-12 relative)."""
    gap = 0.0
    for fast, slow in zip(compiled, reference, strict=True):
        np.testing.assert_array_equal(fast.status, slow.status)
        np.testing.assert_array_equal(fast.phase, slow.phase)
        for fast_parts, slow_parts in (
            (fast.desired, slow.desired),
            (fast.diagnostics, slow.diagnostics),
        ):
            assert fast_parts.keys() == slow_parts.keys()
            for name, value in fast_parts.items():
                np.testing.assert_allclose(value, slow_parts[name], rtol=1e-12, atol=0)
        for a, b in ((fast.v, slow.v), (fast.omega, slow.omega)):
            gap = max(gap, float(np.max(np.abs(a - b))))
    return gap


def _statuses(commands: list) -> set[int]:
    return {int(s) for command in commands for s in command.status}


@pytest.mark.parametrize("case", PAPER_CASES, ids=list(PAPER_CASES))
def test_the_compiled_paper_law_gives_the_references_commands(case):
    settings = replace(
        SimulationSettings(measurement="image", sigma_px=0.5, duration_s=90.0), **PAPER_CASES[case]
    )
    frames = _with_faults(frames_given(PAPER_STARTS_AND_FIG4, settings), singular_at=300)
    compiled, reference = (_replayed(settings, frames, flag) for flag in (True, False))
    gap = _largest_gap(compiled, reference)
    print(f"{case}: largest command gap {gap:.3g}")
    assert gap <= COMMAND_TOLERANCE, f"{case}: commands differ by {gap:.3g}"
    assert {int(p) for c in reference for p in c.phase} == {0, 1, 2, 3}  # every phase
    assert {Status.OK, Status.NON_FINITE} <= _statuses(reference)
    if "offset" not in case:  # h33 = 0, phi = 0 is no singularity of the offset model's L
        assert Status.SINGULAR in _statuses(reference)
    if case == "saturated, stops at the target":
        assert Status.TARGET_REACHED in _statuses(reference)


@pytest.mark.parametrize("case", OTHER_CASES, ids=list(OTHER_CASES))
def test_the_other_compiled_controllers_give_their_references_commands(case):
    control = OTHER_CASES[case]
    settings = SimulationSettings(
        controller=control,
        measurement="image",
        sigma_px=0.5,
        duration_s=120.0,
        camera_offset=OFFSET_CASES.get(case, (0.0, 0.0)),
    )
    frames = _with_faults(frames_given(WIDE_STARTS, settings), wrong_h13_at=900)
    compiled, reference = (_replayed(settings, frames, flag) for flag in (True, False))
    gap = _largest_gap(compiled, reference)
    print(f"{case}: largest command gap {gap:.3g}")
    assert gap <= COMMAND_TOLERANCE, f"{case}: commands differ by {gap:.3g}"
    phases = {int(p) for c in reference for p in c.phase}
    if isinstance(control, ExtendedControl):  # waiting, cross, home, final and align
        assert phases == {0, 1, 2, 3, 4}
    else:  # the regulator has one phase
        assert phases == ({1} if isinstance(control, PoseRegulator) else {0, 1, 2, 3})
    lost = {"decomposition": Status.BAD_HOMOGRAPHY, "pose-oracle": Status.OK}
    assert {Status.OK, lost.get(control.name, Status.NON_FINITE)} <= _statuses(reference)
    if isinstance(control, ExtendedControl):  # the wrong h13 in the final phase saturates
        saturated = np.concatenate([c.diagnostics["saturated"] for c in reference])
        assert saturated.any() and not saturated.all()
        # and on frames where the front end held phi_t, some steer on the bearing read from H
        from_h = np.concatenate([c.diagnostics["bearing_from_h"] for c in reference])
        assert from_h.any() and not from_h.all()


# the car's starts: ahead of the target and turned, one far to the side, one close
CAR_STARTS = np.array(
    [[-3.0, -10.0, math.radians(10)], [2.0, -6.0, math.radians(-20)], [-6.0, -12.0, 0.0],
     [1.0, -4.0, math.radians(15)], [0.3, -2.0, math.radians(5)]]
)  # fmt: skip
CAR_CASES = {
    # six manoeuvres (not the default ten): with noise and the exact check the budget runs out
    # within the 400 s, so that every run also creeps at the goal
    "extended-car, 2 m radius": (
        ExtendedCarControl(max_manoeuvres=6),
        CARS["L 1 m, R 2 m"],
        (0.0, 0.0),
    ),
    "extended-car, 5 m radius, offset camera, the noisy check": (
        ExtendedCarControl(x_ok=NOISY_CHECK[0], phi_ok=NOISY_CHECK[1]),
        CARS["L 2.5 m, R 5 m"],
        (0.4, 0.0),
    ),
}


@pytest.mark.parametrize("case", CAR_CASES, ids=list(CAR_CASES))
def test_the_compiled_car_controller_gives_its_references_commands(case):
    control, car, offset = CAR_CASES[case]
    settings = SimulationSettings(
        controller=control,
        vehicle=car,
        camera_offset=offset,
        measurement="image",
        sigma_px=0.5,
        duration_s=400.0,  # time to back off, approach again and creep to the goal
    )
    frames = _with_faults(frames_given(CAR_STARTS, settings), wrong_h13_at=600)
    compiled, reference = (_replayed(settings, frames, flag) for flag in (True, False))
    gap = _largest_gap(compiled, reference)
    steer_gap = max(
        float(np.max(np.abs(a.steer - b.steer))) for a, b in zip(compiled, reference, strict=True)
    )
    print(f"{case}: largest command gap {gap:.3g}, steering {steer_gap:.3g}")
    assert max(gap, steer_gap) <= COMMAND_TOLERANCE, f"{case}: {gap:.3g}, {steer_gap:.3g}"
    assert {int(p) for c in reference for p in c.phase} == {0, 1, 2}  # waiting, approach, back-off
    assert {Status.OK, Status.NON_FINITE} <= _statuses(reference)
    z_hat = np.array([c.diagnostics["z_hat"] for c in reference])
    assert (np.abs(z_hat) <= control.flip_m).sum(0).min() > 100  # every run creeps at the goal


def test_the_paper_law_kernel_refuses_a_phase_table_it_does_not_implement(monkeypatch):
    paper_law_kernel.check_phases()  # the generated table is the implemented one
    changed = (PHASES[0]._replace(until="T2"), *PHASES[1:])
    monkeypatch.setattr(paper_law_kernel, "PHASES", changed)
    with pytest.raises(RuntimeError, match="derivation/phases.py changed"):
        paper_law_kernel.check_phases()


def test_a_law_the_kernel_does_not_know_runs_on_the_reference(monkeypatch):
    monkeypatch.setitem(paper_law.CONTROL_LAWS, "added", generated.rigid)
    settings = SimulationSettings(
        controller=Controller(law="rederived"), measurement="image", sigma_px=0.5, duration_s=20.0
    )
    frames = frames_given(PAPER_STARTS_AND_FIG4, settings)
    added = Controller(law="added").start(5, settings.control_context())
    known = settings.controller.start(5, settings.control_context())
    assert not added.compiled and known.compiled
    for frame in frames:
        np.testing.assert_array_equal(added.step(frame).v, known.step(frame).v)
