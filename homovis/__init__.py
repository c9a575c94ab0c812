"""homovis: homography-based visual control of a wheeled robot (a unicycle or a car) with one
fixed camera.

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
    "simulate": "homovis.sim.simulation",
    "SimulationSettings": "homovis.sim.simulation",
    "SimulationResult": "homovis.sim.simulation",
    "Controller": "homovis.controllers.paper_law",
    "CONTROL_LAWS": "homovis.controllers.paper_law",
    "Status": "homovis.controllers.paper_law",
    "Command": "homovis.controllers.interface",
    "ControlContext": "homovis.controllers.interface",
    "FrameRecord": "homovis.controllers.interface",
    "make_controller": "homovis.controllers.registry",
    "register_controller": "homovis.controllers.registry",
    "controller_names": "homovis.controllers.registry",
    "TrajectoryOptions": "homovis.controllers.trajectories",
    "Camera": "homovis.model.camera",
    "Vehicle": "homovis.model.vehicle",
    "Plane": "homovis.model.scene",
    "Scene": "homovis.model.scene",
    "make_scene": "homovis.model.scene",
    "take_view": "homovis.model.views",
    "measure": "homovis.vision.frame",
    "measure_views": "homovis.vision.frame",
    "Measurement": "homovis.vision.frame",
    "attraction": "homovis.experiments.attraction",
    "scene_in_view": "homovis.experiments.attraction",
    "run_sweep": "homovis.sim.sweeps",
    "SweepPoint": "homovis.sim.sweeps",
    "reproduce": "homovis.studies.reproduce",
    "load_settings": "homovis.sim.settings_io",
    "settings_json": "homovis.sim.settings_io",
    "plot_run": "homovis.figures.closed_loop",
    "InputError": "homovis.core.validation",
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
