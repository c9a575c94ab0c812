"""The controller registry: every built-in controller, the ones installed packages provide,
and the ones registered at run time, by name.

* ``published``, ``rederived``: the paper's law (``homovis.controllers.paper_law``);
* ``decomposition``, ``pose-oracle``: the polar-coordinate pose regulator on the pose from
  the Malis-Vargas decomposition of H, or on the true pose
  (``homovis.controllers.pose_regulation``);
* ``epipolar``: the epipole-based scheme (``homovis.controllers.epipolar``);
* ``extended``: the wide-basin homography law (``homovis.controllers.extended``);
* ``extended-car``: its counterpart for a car, arcs only (``homovis.controllers.extended_car``);
* ``reeds-shepp``: the car's pose oracle, the shortest path driven on the true pose
  (``homovis.controllers.reeds_shepp``).

The built-in entries are listed here, so the registry is complete whichever module is
imported first.  An installed package adds its own through the entry-point group
``homovis.controllers``: each entry point names a settings class (a frozen dataclass with
the fields of ``ControllerSettings``) and is registered under the entry point's name the
first time the registry is read.  ``register_controller`` adds one at run time.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, is_dataclass
from importlib.metadata import entry_points
from typing import Any

from homovis.controllers.epipolar import EpipolarControl
from homovis.controllers.extended import ExtendedControl
from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.interface import ControllerSettings
from homovis.controllers.paper_law import Controller
from homovis.controllers.pose_regulation import SOURCES, PoseRegulator
from homovis.controllers.reeds_shepp import ReedsSheppOracle
from homovis.core.validation import InputError, require_choice, require_known_fields

ENTRY_POINT_GROUP = "homovis.controllers"


@dataclass(frozen=True)
class Registered:
    """A registry entry.

    Parameters
    ----------
    name : str
        The controller's name (``homovis simulate --controller NAME``).
    settings_type : type
        Its settings class.
    fixed : dict
        The fields that make ``settings_type`` this controller (e.g. ``law="published"``).
    """

    name: str
    settings_type: type
    fixed: dict[str, Any]


BUILT_IN: tuple[Registered, ...] = (
    Registered("published", Controller, {"law": "published"}),
    Registered("rederived", Controller, {"law": "rederived"}),
    *(Registered(name, PoseRegulator, {"source": source}) for source, name in SOURCES.items()),
    Registered("epipolar", EpipolarControl, {}),
    Registered("extended", ExtendedControl, {}),
    Registered("extended-car", ExtendedCarControl, {}),
    Registered("reeds-shepp", ReedsSheppOracle, {}),
)
_REGISTRY: dict[str, Registered] = {entry.name: entry for entry in BUILT_IN}
_PLUGINS_LOADED = False


def registered() -> dict[str, Registered]:
    """Every registered controller: built-in, installed packages' (entry points, loaded on the
    first call), and those registered at run time.

    Returns
    -------
    dict
        Name -> ``Registered``.
    """
    global _PLUGINS_LOADED
    if not _PLUGINS_LOADED:
        _PLUGINS_LOADED = True
        for point in entry_points(group=ENTRY_POINT_GROUP):
            register_controller(point.name, point.load())
    return _REGISTRY


def controller_names() -> list[str]:
    """The registered controllers' names.

    Returns
    -------
    list of str
        Sorted.
    """
    return sorted(registered())


def register_controller(name: str, settings_type: type, **fixed: Any) -> None:
    """Make ``settings_type(**fixed, **options)`` available as controller ``name``.

    Parameters
    ----------
    name : str
        The registry key; registering the same entry twice is allowed, a different one
        under a taken name is an ``InputError``.
    settings_type : type
        The settings class (see ``ControllerSettings``).
    **fixed
        Fields that make ``settings_type`` this controller.
    """
    entry = Registered(name, settings_type, fixed)
    if name in _REGISTRY and _REGISTRY[name] != entry:
        raise InputError(f"a different controller is already registered as {name!r}")
    _REGISTRY[name] = entry


def make_controller(name: str, **options: Any) -> ControllerSettings:
    """The settings of the registered controller ``name`` with ``options`` changed.

    Parameters
    ----------
    name : str
        A registered controller's name.
    **options
        Settings fields to change from that controller's defaults.

    Returns
    -------
    ControllerSettings
        The controller's settings.
    """
    entry = _entry(name)
    return entry.settings_type(**{**entry.fixed, **options})


def controller_record(controller: ControllerSettings) -> dict[str, Any]:
    """The settings as plain data with their registry name (for JSON).

    Parameters
    ----------
    controller : ControllerSettings

    Returns
    -------
    dict
        ``name`` and every field.
    """
    values = {f.name: getattr(controller, f.name) for f in fields(controller)}  # type: ignore[arg-type]
    plain = {
        name: asdict(value) if is_dataclass(value) and not isinstance(value, type) else value
        for name, value in values.items()
    }  # nested settings (a controller's near_goal) as dicts, which its type accepts back
    return {"name": controller.name, **plain}


def controller_from_record(record: dict[str, Any]) -> ControllerSettings:
    """The inverse of ``controller_record``.

    Parameters
    ----------
    record : dict
        ``name`` and fields.

    Returns
    -------
    ControllerSettings

    Raises
    ------
    InputError
        If the name is not registered.
    """
    values = dict(record)
    entry = _entry(values.pop("name", None))
    require_known_fields(f"controller {entry.name!r}", values, entry.settings_type)
    return entry.settings_type(**values)


def is_registered(controller: object) -> bool:
    """Whether ``controller`` is the settings of a registered controller (its name is
    registered and it is of that entry's type).

    Parameters
    ----------
    controller : object

    Returns
    -------
    bool
    """
    if not isinstance(controller, ControllerSettings):
        return False
    entry = registered().get(controller.name)
    return entry is not None and isinstance(controller, entry.settings_type)


def _entry(name: object) -> Registered:
    entries = registered()
    return entries[require_choice("controller", name, sorted(entries))]
