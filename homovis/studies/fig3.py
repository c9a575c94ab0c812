"""Fig. 3: the paper's three starts, desired trajectories and paths, and the scene points'
image tracks.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.figures.closed_loop import fig3_figure
from homovis.figures.images import image_tracks_figure
from homovis.studies.report import Section
from homovis.studies.rows import run_rows
from homovis.studies.study import Config, Task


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
    return [Task(loops.fig3)]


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
    [result] = results
    labels = list(loops.FIG3_STARTS)
    tracks = [(label, result.pose[:, i]) for i, label in enumerate(labels)]
    figures = {
        "image_tracks.png": image_tracks_figure(result.settings.camera, result.scene, tracks),
        "fig3_trajectories_and_paths.png": fig3_figure(result, labels),
    }
    return [
        Section(
            "Fig. 3: desired trajectories and paths",
            "Published controller, exact measurements, rigid world. Figure "
            "`fig3_trajectories_and_paths.png`, data `fig3.csv`; the scene points' image "
            "trajectories against the image border: `image_tracks.png`.",
            run_rows(result, labels),
            figures=figures,
            series={"fig3.csv": [(label, result, i) for i, label in enumerate(labels)]},
        )
    ]
