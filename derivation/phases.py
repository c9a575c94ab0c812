"""The Section IV-C state machine, described once: its phases, when each runs, what it captures.

Every implementation reads this description: ``python -m derivation`` emits it as the data
table ``homovis/generated/phase_logic.py`` (read by the NumPy trajectories of
``homovis.controllers.trajectories`` and by the CasADi loop) and as the body of the C function
``homovis_desired``.  Nothing else states when a phase begins or what it captures.

Rules shared by every implementation (time t counts from a run's first valid frame):

* phase p runs while ``t <= until`` and after the previous phase's ``until``;
* its ``captures`` are taken from the measured values at the first frame with
  ``t >= `` the previous phase's ``until`` (t >= 0 for phase 1; so the T1 capture happens at
  t = T1, still in phase 1, when a frame falls exactly there);
* its desired (h13, h33) and rates come from the generated function ``function`` of
  ``homovis.generated.trajectories``; where ``fallback`` holds (|captured| below an option),
  the fallback function's ``replaces`` outputs are used instead;
* a phase with no function holds H = I: h13_d = 0, h33_d = 1, rates 0.
"""

from __future__ import annotations

from dataclasses import dataclass

from derivation.symbols import T1, T2, h13, h13_0, h13_T1, h33, h33_0, phi_t, phi_t_0, phi_t_T1


@dataclass(frozen=True)
class Fallback:
    """Use ``function``'s ``replaces`` outputs where |``captured``| < the option ``below``."""

    captured: str
    below: str  # name of the TrajectoryOptions field (C: trajectory-state field)
    function: str
    replaces: tuple[str, ...]


@dataclass(frozen=True)
class PhaseSpec:
    number: int
    name: str
    until: str | None  # the switch time ending the phase (None: it never ends)
    captures: tuple[tuple[str, str], ...]  # (captured value, measured value it is taken from)
    function: str | None  # generated trajectory function (None: hold H = I)
    fallback: Fallback | None = None


def _names(pairs):
    return tuple((captured.name, measured.name) for captured, measured in pairs)


PHASES = (
    PhaseSpec(
        1,
        "approach",
        T1.name,
        _names(((h13_0, h13), (h33_0, h33), (phi_t_0, phi_t))),
        "phase_1",
    ),
    PhaseSpec(
        2,
        "align",
        T2.name,
        _names(((h13_T1, h13), (phi_t_T1, phi_t))),
        "phase_2",
        Fallback(phi_t_T1.name, "phi_t_min_rad", "phase_2_fallback", ("h13_d", "h13_d_dt")),
    ),
    PhaseSpec(3, "hold", None, (), None),
)


def python_module(header: str) -> str:
    """``homovis/generated/phase_logic.py``: the description as plain data."""
    lines = [repr(spec) for spec in PHASES]
    return (
        header
        + '"""The Section IV-C state machine as data; derivation/phases.py states the rules."""\n'
        + "\nfrom typing import NamedTuple\n\n__all__ = ('PHASES', 'PhaseSpec', 'Fallback')\n\n\n"
        + "class Fallback(NamedTuple):\n    captured: str\n    below: str\n    function: str\n"
        + "    replaces: tuple\n\n\n"
        + "class PhaseSpec(NamedTuple):\n    number: int\n    name: str\n    until: str | None\n"
        + "    captures: tuple\n    function: str | None\n    fallback: Fallback | None = None\n"
        + "\n\nPHASES = (\n"
        + "".join(f"    {line},\n" for line in lines)
        + ")\n"
    )
