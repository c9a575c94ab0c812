"""The rendered-image study of ``homovis reproduce --extended``: the real-image front end's
accuracy on rendered pairs per detector, and closed loops on rendered images.

Only with ``--extended`` (it takes tens of minutes: a rendered pair measured by detection
costs about 0.3 s; the closed loops run on the tracking front end, ``homovis.images.tracking``,
about 15 ms a frame with the rendering).
A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``).
"""

from __future__ import annotations

import numpy as np

from homovis.experiments import closed_loop as loops
from homovis.experiments.rendered import (
    QUANTITIES,
    TARGETS,
    PairError,
    accuracy_poses,
    pair_errors,
    rendered_loop,
    summary,
)
from homovis.figures.rendered import accuracy_figure
from homovis.studies.report import Section
from homovis.studies.study import Config, Task

CONFIGURATIONS = {
    "sift, colour": ("sift", False),
    "sift, grey": ("sift", True),
    "orb, colour": ("orb", False),
}
CHUNKS = 4  # tasks per configuration
LOOP_CONTROLLERS = ("published", "extended")  # closed on rendered images from each start


def loop_starts() -> np.ndarray:
    """The paper's four starts (the start of Fig. 4 among them).

    Returns
    -------
    numpy.ndarray
        (4, 3) x [m], z [m], phi [rad].
    """
    return loops.starts_array(loops.PAPER_STARTS)


def tasks(config: Config) -> list[Task]:
    """Every task; none unless ``config.extended``.

    Parameters
    ----------
    config : Config
        What this reproduce run varies (quick mode, the controllers, ``--extended``).

    Returns
    -------
    list of Task
        Plain function calls an executor can run anywhere.
    """
    if not config.extended:
        return []
    poses = accuracy_poses()
    chunks = np.array_split(np.arange(len(poses)), CHUNKS)
    pairs = [
        Task(pair_errors, (poses[index], detector, grey, int(index[0])))
        for detector, grey in CONFIGURATIONS.values()
        for index in chunks
    ]
    loops_of = [
        Task(rendered_loop, (start, 0, c)) for c in LOOP_CONTROLLERS for start in loop_starts()
    ]
    return pairs + loops_of


def sections(results: list, config: Config) -> list[Section]:
    """The accuracy table per detector and the closed loops (only with ``--extended``).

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
    if not config.extended:
        return []
    rows_of: dict[str, list[PairError]] = {}
    for k, label in enumerate(CONFIGURATIONS):  # CHUNKS results per configuration, in order
        parts = results[k * CHUNKS : (k + 1) * CHUNKS]
        rows_of[label] = [row for part in parts for row in part]
    loops_rows = results[len(CONFIGURATIONS) * CHUNKS :]
    table = [_summary_row(label, rows) for label, rows in rows_of.items()]
    text = (
        "Rendered pairs (`homovis.experiments.rendered`): every pose of the region-of-attraction "
        f"grid with the target ahead and a near grid ({len(accuracy_poses())} poses), rendered "
        "with blur 0.5 px and sensor noise of 2 grey levels, measured by "
        "`homovis.images.pair.measure_images` against the target image; errors against eq. (3) and "
        "the pose, over the pairs in the field of work (1.5-25 m from the target, panels over "
        "2 % of the image or more). Targets at the median: "
        + ", ".join(f"{name} <= {bound:g}" for name, bound in TARGETS.items())
        + ", p90 within twice that. Closed loops on rendered images: the paper's law (100 s) and "
        "`extended` (150 s), one run per start."
    )
    return [
        Section(
            "Rendered images",
            text,
            table,
            csv_name="rendered_accuracy.csv",
            figures={"rendered_accuracy.png": accuracy_figure(rows_of)},
            extra_rows={
                "rendered_pairs.csv": [
                    _pair_row(label, r) for label, rs in rows_of.items() for r in rs
                ],
                "rendered_loops.csv": list(loops_rows),
            },
        ),
        Section(
            "Closed loops on rendered images",
            "The paper's law (100 s) and `extended` (its default 150 s), one run per start; "
            "target 5 cm and 0.5 deg.",
            list(loops_rows),
        ),
    ]


def _summary_row(label: str, rows: list[PairError]) -> dict:
    s = summary(rows)
    row: dict = {"configuration": label, "pairs in the field of work": s["in_field_of_work"]}
    row["no measurement"], row["phi_t held"] = s["not_measured"], s["phi_t_held"]
    for name in QUANTITIES:
        median, p90 = s[f"{name}_median"], s[f"{name}_p90"]
        met = median <= TARGETS[name] and p90 <= 2 * TARGETS[name]
        row[f"{name} median / p90"] = f"{median:.3g} / {p90:.3g} ({'met' if met else 'missed'})"
    return row


def _pair_row(label: str, row: PairError) -> dict:
    x, z, phi = row.pose
    return {
        "configuration": label,
        "x_m": x,
        "z_m": z,
        "phi_deg": float(np.degrees(phi)),
        "status": row.status,
        "in_field_of_work": row.in_field_of_work,
        **{f"error_{k}": v for k, v in row.errors.items()},
        "plane_matches": row.matches[0],
        "parallax_matches": row.matches[1],
        "rejected_matches": row.matches[2],
    }
