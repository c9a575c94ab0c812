"""Simulation settings as strict JSON and back, so that any run can be replayed from a file.

``settings_json`` writes ``SimulationSettings.describe()`` with infinite limits as the string
"inf" (strict JSON has no infinity); ``settings_from_dict`` rebuilds the nested dataclasses
from such a record; ``load_settings`` reads a file written by either ``settings_json`` or
``homovis simulate --json`` (its "settings" entry).
"""

from __future__ import annotations

import json
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

from homovis.controllers.registry import controller_from_record
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.core.validation import InputError, require_known_fields
from homovis.images.calibration import Lens
from homovis.images.tracking import TrackerOptions
from homovis.model.camera import Camera
from homovis.model.scene import Plane
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings

NESTED = {
    "trajectory": TrajectoryOptions,
    "camera": Camera,
    "plane": Plane,
    "tracker": TrackerOptions,
    "vehicle": Vehicle,
    "lens": Lens,
}
# nested settings whose default is None: a record may give None for them
OPTIONAL = {f.name for f in fields(SimulationSettings) if f.name in NESTED and f.default is None}


def json_safe(value: Any) -> Any:
    """Plain data as strict JSON values: tuples become lists, infinities the string "inf".

    Parameters
    ----------
    value : object

    Returns
    -------
    object
    """
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def settings_json(settings: SimulationSettings) -> str:
    """The settings as an indented strict-JSON document.

    Parameters
    ----------
    settings : SimulationSettings

    Returns
    -------
    str
    """
    return json.dumps(json_safe(settings.describe()), indent=2, allow_nan=False) + "\n"


def settings_from_dict(record: dict[str, Any]) -> SimulationSettings:
    """``SimulationSettings`` from ``describe()`` output, also after a JSON round trip.

    Parameters
    ----------
    record : dict

    Returns
    -------
    SimulationSettings

    Raises
    ------
    InputError
        On an unknown controller or a value out of range.
    """
    values = dict(record)
    require_known_fields("settings", values, SimulationSettings)
    for name, kind in NESTED.items():
        if name in values and not (values[name] is None and name in OPTIONAL):
            values[name] = kind(**_fields(name, values[name], kind))
    if "controller" in values:
        values["controller"] = controller_from_record(_fields("controller", values["controller"]))
    for name in ("bad_frames", "target_tolerance", "camera_offset"):
        if values.get(name) is not None:
            if not isinstance(values[name], (list, tuple)):
                raise InputError(f"settings entry {name!r} must be a list, got {values[name]!r}")
            values[name] = tuple(values[name])
    if isinstance(values.get("faults"), list):
        values["faults"] = tuple(
            tuple(entry) if isinstance(entry, list) else entry for entry in values["faults"]
        )
    return SimulationSettings(**values)


def _fields(name: str, entry: Any, kind: type | None = None) -> dict[str, Any]:
    """A nested record's fields, numbers restored; an InputError for anything but a mapping of
    ``kind``'s fields (``kind`` None: any, the registry checks the controller's)."""
    if not isinstance(entry, dict):
        raise InputError(f"settings entry {name!r} must be a mapping of its fields, got {entry!r}")
    if kind is not None:
        require_known_fields(f"settings entry {name!r}", entry, kind)
    return {key: _number(item) for key, item in entry.items()}


def load_settings(path: Path | str) -> SimulationSettings:
    """Settings from a JSON file.

    Parameters
    ----------
    path : path-like
        A settings record, or a ``homovis simulate --json`` record.

    Returns
    -------
    SimulationSettings

    Raises
    ------
    InputError
        If the file cannot be read or does not hold valid settings.
    """
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"cannot read settings file {str(path)!r}: {error}") from None
    if isinstance(record, dict) and isinstance(record.get("settings"), dict):
        record = record["settings"]
    if not isinstance(record, dict):
        raise InputError(f"settings file {str(path)!r} does not hold a settings record")
    try:
        return settings_from_dict(record)
    except TypeError as error:
        raise InputError(f"settings file {str(path)!r}: {error}") from None


def _number(value: Any) -> Any:
    """Undo ``json_safe`` for one value ("inf" back to infinity, lists back to tuples)."""
    if isinstance(value, str) and value in ("inf", "-inf"):
        return float(value)
    return tuple(value) if isinstance(value, list) else value
