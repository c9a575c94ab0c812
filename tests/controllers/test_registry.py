"""The controller registry: complete in a fresh interpreter, open to installed packages,
and every built-in controller's defaults park it from the paper's starts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from homovis.cli.main import main
from homovis.controllers.interface import supported_vehicles
from homovis.controllers.registry import (
    BUILT_IN,
    controller_names,
    make_controller,
    register_controller,
)
from homovis.core.validation import InputError
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, simulate

BUILT_IN_NAMES = sorted(entry.name for entry in BUILT_IN)


def _fresh(code: str, **environment: str) -> str:
    """What ``code`` prints in a new interpreter."""
    env = {**os.environ, **environment}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    return done.stdout.strip()


def test_built_in_controllers_are_the_six_of_the_comparison_and_the_two_for_cars():
    unicycle = ["decomposition", "epipolar", "extended", "pose-oracle", "published", "rederived"]
    assert BUILT_IN_NAMES == sorted([*unicycle, "extended-car", "reeds-shepp"])
    cars = [name for name in BUILT_IN_NAMES if "car" in supported_vehicles(make_controller(name))]
    assert cars == ["extended-car", "reeds-shepp"]


@pytest.mark.parametrize(
    "first_import",
    ["homovis.controllers.interface", "homovis.controllers.paper_law", "homovis"],
)
def test_a_fresh_interpreter_lists_every_built_in_controller(first_import):
    code = (
        f"import {first_import}\n"
        "from homovis.controllers.registry import controller_names, make_controller\n"
        "make_controller('extended')\n"
        "print(','.join(controller_names()))"
    )
    assert _fresh(code).split(",") == BUILT_IN_NAMES


@pytest.mark.parametrize("name", BUILT_IN_NAMES)
def test_every_controller_declares_the_contract(name):
    controller = make_controller(name)
    assert controller.name == name
    assert controller.default_duration_s > 0
    assert controller.alpha_x > 0
    assumed = controller.n_z_over_d
    assert assumed is None or assumed < 0  # the plane lies in front of the target camera


def test_a_different_controller_under_a_taken_name_is_refused():
    with pytest.raises(InputError, match="already registered"):
        register_controller("published", type("Other", (), {}))
    with pytest.raises(InputError, match="controller must be one of"):
        make_controller("no-such-controller")


TOY_PACKAGE = '''
from dataclasses import dataclass

import numpy as np

from homovis.controllers.interface import Command


@dataclass(frozen=True)
class Toy:
    """Stands still: a third-party controller in a few lines."""

    name: str = "toy"
    default_duration_s: float = 1.0
    alpha_x: float = 1000.0
    n_z_over_d: float | None = None

    def start(self, runs, context):
        return self

    def step(self, frame):
        zeros = np.zeros_like(frame.h13)
        return Command(zeros, zeros, np.zeros(zeros.shape, int), frame.started.astype(int))
'''


@pytest.fixture(scope="module")
def toy_install(tmp_path_factory) -> Path:
    """A small package with a ``homovis.controllers`` entry point, installed by pip into a
    folder of its own."""
    source = tmp_path_factory.mktemp("toy_source")
    (source / "toy_controller.py").write_text(textwrap.dedent(TOY_PACKAGE))
    (source / "pyproject.toml").write_text(
        textwrap.dedent(
            """
            [build-system]
            requires = ["setuptools>=68"]
            build-backend = "setuptools.build_meta"

            [project]
            name = "toy-controller"
            version = "0.1"

            [project.entry-points."homovis.controllers"]
            toy = "toy_controller:Toy"

            [tool.setuptools]
            py-modules = ["toy_controller"]
            """
        )
    )
    target = tmp_path_factory.mktemp("toy_site")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
        + ["--target", str(target), str(source)],
        check=True,
        capture_output=True,
    )
    return target


def test_an_installed_package_registers_its_controller_through_the_entry_point(toy_install):
    code = (
        "from homovis.controllers.registry import controller_names\n"
        "print(','.join(controller_names()))"
    )
    names = _fresh(code, PYTHONPATH=str(toy_install)).split(",")
    assert names == sorted([*BUILT_IN_NAMES, "toy"])
    run = (
        "import json, sys\n"
        "from homovis.cli.main import main\n"
        "sys.exit(main(['simulate', '--start', '-1', '-5', '0', '--controller', 'toy',"
        " '--measurement', 'exact']))"
    )
    printed = _fresh(run, PYTHONPATH=str(toy_install))
    assert "x = -1.0000 m, z = -5.0000 m" in printed  # it stood still for its 1 s


@pytest.mark.parametrize("name", BUILT_IN_NAMES)
def test_defaults_park_every_controller_from_the_paper_starts(name):
    """With nothing but the controller and exact measurements, each built-in controller ends
    within 1 cm and 0.5 deg from the paper's four starts (issue: defaults that work)."""
    controller = make_controller(name)
    drives = supported_vehicles(controller)
    vehicle = Vehicle("car") if "unicycle" not in drives else Vehicle()
    settings = SimulationSettings(
        controller=controller,
        measurement="exact",
        duration_s=controller.default_duration_s,
        vehicle=vehicle,
    )
    result = simulate(starts_array(PAPER_STARTS), settings)
    assert result.final_position_error_m.max() <= 0.01, result.final_position_error_m
    assert result.final_orientation_error_deg.max() <= 0.5, result.final_orientation_error_deg


@pytest.mark.parametrize("name", ["epipolar", "decomposition"])
def test_the_cli_runs_a_controller_for_its_own_default_duration(name, tmp_path):
    out = tmp_path / "run.json"
    arguments = ["simulate", "--start", "-10", "-25", "-5", "--controller", name]
    assert main([*arguments, "--measurement", "exact", "--json", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["settings"]["duration_s"] == make_controller(name).default_duration_s
    assert record["final_position_error_m"] <= 0.01


def test_the_cli_help_states_each_controllers_default_duration(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in controller_names():
        assert f"{name} {make_controller(name).default_duration_s:g}" in text
