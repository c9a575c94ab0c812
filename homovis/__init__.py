"""homovis: homography-based visual control of a unicycle robot with one fixed camera.

The public API, for notebooks and scripts (``import homovis as hv``)::

    result = hv.simulate([-5.0, -15.0, 0.0873], hv.SimulationSettings(sigma_px=0.3))
    hv.plot_run(result).savefig("run.png")

Every name is imported on first use, so ``import homovis`` stays cheap.  Results keep
their shapes documented on their classes: ``SimulationResult`` arrays are
(frames, runs, ...) with time first; ``Measurement`` fields have the batch shape first.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "simulate": "homovis.simulation",
    "SimulationSettings": "homovis.simulation",
    "SimulationResult": "homovis.simulation",
    "Controller": "homovis.controller",
    "CONTROL_LAWS": "homovis.controller",
    "Status": "homovis.controller",
    "TrajectoryOptions": "homovis.desired_trajectories",
    "Camera": "homovis.camera",
    "Plane": "homovis.scene",
    "Scene": "homovis.scene",
    "make_scene": "homovis.scene",
    "take_view": "homovis.imaging",
    "measure": "homovis.vision",
    "measure_views": "homovis.vision",
    "Measurement": "homovis.vision",
    "attraction": "homovis.experiments.attraction",
    "scene_in_view": "homovis.experiments.attraction",
    "run_sweep": "homovis.sweeps",
    "SweepPoint": "homovis.sweeps",
    "reproduce": "homovis.reproduce",
    "load_settings": "homovis.settings_io",
    "settings_json": "homovis.settings_io",
    "plot_run": "homovis.figures.closed_loop",
    "InputError": "homovis.validation",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'homovis' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
