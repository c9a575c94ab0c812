"""The Lyapunov check of Section IV-D along the paper's runs.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.studies.report import Section
from homovis.studies.study import Config, Task

LYAPUNOV_CASES = [(law, label) for law in loops.LAWS for label in loops.PAPER_STARTS]


def sections(results: list, config: Config) -> list[Section]:
    """The study's report sections from its tasks' results.

    Parameters
    ----------
    results : list
        The tasks' results, in the order of ``tasks(config)``.
    config : Config
        The same configuration.

    Returns
    -------
    list of Section
        The study's report sections.
    """
    rows = [
        {
            "controller": law,
            "start": label,
            "fraction_V_not_increasing": summary["fraction_not_increasing"],
            "max_V_dot_per_s": summary["max_V_dot"],
            "t_of_max_s": summary["t_of_max_V_dot"],
            "V_increases_on_s": "; ".join(
                f"{a:.1f}-{b:.1f}" for a, b in summary["positive_intervals_s"]
            ),
            "integration": summary["failure"] or f"reached t = {summary['t_end']:.0f} s",
        }
        for (law, label), summary in zip(LYAPUNOV_CASES, results, strict=True)
    ]
    return [
        Section(
            "Lyapunov function (12)-(13) along the continuous exact loop (CasADi)",
            "V = (z - z_d)^2/2 + (phi - phi_d)^2/2 with, for t <= T1, z_d and phi_d the pose on "
            "the robot's current line to the target where eq. (3) equals (h13d, h33d) (the paper "
            "leaves them undefined), and z_d = phi_d = 0 for t > T1 (Table I). dV/dt from eq. "
            "(13) with the references' rates by automatic differentiation; 'increases' means "
            "dV/dt > 1e-9 /s. V adds m^2 and rad^2 as plain SI numbers, as eq. (12) does, so V "
            "and dV/dt carry no single unit. The paper claims dV/dt < 0 throughout; where the "
            "table shows increases, the claim fails for that run.",
            rows,
            csv_name="lyapunov.csv",
        )
    ]


def tasks(config: Config) -> list[Task]:
    """The study's tasks.

    Parameters
    ----------
    config : Config
        What this reproduce run varies (quick mode, the controllers, ``--extended``).

    Returns
    -------
    list of Task
        Plain function calls an executor can run anywhere.
    """
    return [Task(loops.lyapunov_check, case) for case in LYAPUNOV_CASES]
