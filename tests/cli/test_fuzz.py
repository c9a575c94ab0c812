"""The boundary under fuzzing: hypothesis draws arguments for every subcommand, settings files
and constructor arguments (any type, NaN, huge values, missing and extra keys).

Every example must end in an exit code documented for its subcommand (or an ``InputError`` from
the Python API), never a traceback.  CLI examples run with ``--validate`` and stop before any
work; a sample of the valid ``simulate`` ones also runs end to end, for at most 2 s.
"""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from homovis.cli.boundary import EXIT_CODES
from homovis.controllers.interface import supported_vehicles
from homovis.controllers.registry import controller_names, make_controller
from homovis.core.validation import InputError
from homovis.experiments.settings_bounds import BOUNDED_SETTINGS
from homovis.sim.settings_io import settings_from_dict
from homovis.sim.simulation import MAY_BE_NONE, SimulationSettings

FUZZ = settings(
    max_examples=400,
    deadline=10_000,  # ms: no example may take 10 s
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,  # the same examples on every run: the suite's result depends on the code
)
END_TO_END = 50  # valid simulate examples that also run, for at most 2 s each

# numbers as a user may type them, from the sensible to the absurd
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-30.0, 30.0),
    st.integers(-(10**12), 10**12),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1e300, 1e5, -1e1, 0.5]),
)
TOKENS = st.one_of(
    NUMBERS.map(str),
    st.sampled_from(["nan", "inf", "-inf", "-1e1", "abc", "", "--", "1,5", "0x10", "1e999"]),
    st.text(max_size=6),
)


def _check(run_homovis, command: str, argv: list[str]) -> int:
    code, error = run_homovis(argv)
    assert code in set(EXIT_CODES[command].values()), (argv, code, error)
    if code == 2:  # bad input: one line, no traceback
        lines = error.strip().splitlines()
        assert lines and len(lines) <= 2 and "Traceback" not in error, (argv, error)
    return code


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """Images, folders and settings files the strategies point at."""
    root = tmp_path_factory.mktemp("fuzz")
    rng = np.random.default_rng(0)
    noise = (rng.uniform(size=(48, 64)) * 255).astype(np.uint8)
    Image.fromarray(noise).save(root / "a.png")
    Image.fromarray(np.ascontiguousarray(noise[:, ::-1])).save(root / "b.png")
    Image.fromarray(noise[:40]).save(root / "small.png")
    (root / "not_an_image.png").write_text("no pixels here")
    (root / "settings.json").write_text(json.dumps(SimulationSettings().describe(), default=str))
    (root / "broken.json").write_text("{ not json")
    # calibration files for the 64 x 48 images: a good ROS camera_info, one with skew, junk
    camera = "image_width: 64\nimage_height: 48\ncamera_matrix: {{rows: 3, cols: 3, data: {k}}}\n"
    (root / "camera.yaml").write_text(camera.format(k="[60, 0, 32, 0, 60, 24, 0, 0, 1]"))
    (root / "skewed.yaml").write_text(camera.format(k="[60, 1, 32, 0, 60, 24, 0, 0, 1]"))
    (root / "junk.yaml").write_text("camera_matrix: [1, 2\n")
    # image sequences for track: a folder of two frames, an empty folder, a broken video
    (root / "frames").mkdir()
    Image.fromarray(noise).save(root / "frames" / "0.png")
    Image.fromarray(noise).save(root / "frames" / "1.png")
    (root / "empty").mkdir()
    (root / "broken.avi").write_text("no frames here")
    (root / "broken_bag").mkdir()
    (root / "broken_bag" / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    (root / "broken.mcap").write_text("no records here")
    (root / "out").mkdir()
    return {
        path.name: path
        for path in [*root.iterdir(), root / "missing" / "x.json", root / "out" / "r.json"]
    }


def _paths(files: dict[str, Path], *names: str):
    return st.sampled_from([str(files[name]) for name in names] + ["", "/", "/proc/x/y.json"])


def _options(pairs: dict[str, st.SearchStrategy]) -> st.SearchStrategy[list[str]]:
    """Any subset of the options, each with its drawn value(s)."""
    chosen = st.lists(st.sampled_from(sorted(pairs)), unique=True, max_size=len(pairs))
    return chosen.flatmap(
        lambda names: st.tuples(*(pairs[name] for name in names)).map(
            lambda values: [
                token for name, value in zip(names, values, strict=True) for token in [name, *value]
            ]
        )
    )


def _values(count: int = 1) -> st.SearchStrategy[list[str]]:
    return st.lists(TOKENS, min_size=count, max_size=count)


def _simulate_arguments(files):
    sensible = st.lists(st.floats(-30.0, 30.0).map(str), min_size=3, max_size=3)
    start = st.one_of(sensible, sensible, sensible, _values(3), _values(2))  # mostly sensible
    options = {
        "--noise": _values(),
        "--seed": _values(),
        "--controller": st.one_of(st.sampled_from(controller_names()), TOKENS).map(lambda v: [v]),
        "--measurement": st.sampled_from(["exact", "image", "rendered", "video"]).map(
            lambda v: [v]
        ),
        "--duration": _values(),
        "--period": _values(),
        "--gains": _values(2),
        "--switch-times": _values(2),
        "--kt": _values(),
        "--focal-length": _values(),
        "--camera": _paths(files, "camera.yaml", "skewed.yaml", "junk.yaml").map(lambda v: [v]),
        "--plane-points": _values(),
        "--offplane-points": _values(),
        "--vmax": _values(),
        "--wmax": _values(),
        "--latency": _values(),
        "--front-end": st.sampled_from(["track", "detect", "klt"]).map(lambda v: [v]),
        "--realtime": st.just([]),
        "--frame-cost": _values(),
        "--camera-offset": st.integers(1, 3).flatmap(_values),
        "--world": st.sampled_from(["rigid", "printed", "flat"]).map(lambda v: [v]),
        "--settings": _paths(files, "settings.json", "broken.json", "a.png").map(lambda v: [v]),
        "--json": _paths(files, "r.json", "x.json", "out").map(lambda v: [v]),
        "--plot": st.sampled_from(["run.png", "run.xyz", "missing/run.png"]).map(lambda v: [v]),
        "--record": st.sampled_from(["run.mcap", "run.db3", "missing/run.mcap"]).map(lambda v: [v]),
        "--observer": st.sampled_from(["none", "ekf", "ukf"]).map(lambda v: [v]),
        "--estimator": st.sampled_from(["dlt", "planar", "robust", "ransac"]).map(lambda v: [v]),
        "--wrong-matches": _values(),
        "--vehicle": st.sampled_from(["unicycle", "car", "truck"]).map(lambda v: [v]),
        "--wheelbase": _values(),
        "--max-steer": _values(),
    }
    return st.tuples(start, _options(options)).map(
        lambda drawn: ["simulate", "--start", *drawn[0], *drawn[1]]
    )


@FUZZ
@given(data=st.data())
def test_simulate_arguments(files, run_homovis, data):
    argv = data.draw(_simulate_arguments(files))
    _check(run_homovis, "simulate", [*argv, "--validate"])


@settings(FUZZ, max_examples=END_TO_END)
@given(
    start=st.tuples(st.floats(-12, 12), st.floats(-25, 5), st.floats(-40, 40)),
    controller=st.sampled_from(controller_names()),
    measurement=st.sampled_from(["exact", "image"]),
    noise=st.floats(0.0, 2.0),
)
def test_valid_simulate_examples_also_run(run_homovis, start, controller, measurement, noise):
    argv = ["simulate", "--start", *map(str, start), "--controller", controller]
    argv += ["--measurement", measurement, "--noise", str(noise), "--duration", "2"]
    if "car" in supported_vehicles(make_controller(controller)):
        argv += ["--vehicle", "car"]
    assert _check(run_homovis, "simulate", argv) == 0


@FUZZ
@given(data=st.data())
def test_measure_arguments(files, run_homovis, data):
    images = _paths(files, "a.png", "b.png", "small.png", "not_an_image.png", "x.json")
    options = {
        "--alpha-x": _values(),
        "--principal-point": _values(2),
        "--ratio": _values(),
        "--camera": _paths(files, "camera.yaml", "skewed.yaml", "junk.yaml", "a.png").map(
            lambda v: [v]
        ),
        "--detector": st.sampled_from(["sift", "orb", "akaze", "surf"]).map(lambda v: [v]),
        "--json": _paths(files, "r.json", "x.json").map(lambda v: [v]),
        "--plot": st.sampled_from(["m.png", "m.xyz"]).map(lambda v: [v]),
    }
    argv = ["measure", data.draw(images), data.draw(images), *data.draw(_options(options))]
    _check(run_homovis, "measure", [*argv, "--validate"])


@FUZZ
@given(data=st.data())
def test_track_arguments(files, run_homovis, data):
    images = _paths(files, "a.png", "small.png", "not_an_image.png", "broken.mcap")
    sources = _paths(
        files, "frames", "empty", "broken.avi", "broken_bag", "broken.mcap", "a.png", "x.json"
    )
    options = {
        "--camera": _paths(files, "camera.yaml", "skewed.yaml", "junk.yaml").map(lambda v: [v]),
        "--alpha-x": _values(),
        "--principal-point": _values(2),
        "--controller": st.one_of(st.sampled_from(controller_names()), TOKENS).map(lambda v: [v]),
        "--fps": _values(),
        "--topic": st.one_of(st.just("/camera/image"), TOKENS).map(lambda v: [v]),
        "--front-end": st.sampled_from(["track", "detect", "klt"]).map(lambda v: [v]),
        "--adopt-after": _values(),
        "--observer": st.sampled_from(["none", "ekf", "ukf"]).map(lambda v: [v]),
        "--out": st.sampled_from(["r.jsonl", "r.csv", "r.txt", "missing/r.csv"]).map(
            lambda v: [str(files["out"] / v)]
        ),
        "--seed": _values(),
        "--record": st.sampled_from(["r.mcap", "r.bag", "missing/r.mcap"]).map(
            lambda v: [str(files["out"] / v)]
        ),
    }
    argv = ["track", data.draw(images), data.draw(sources), *data.draw(_options(options))]
    _check(run_homovis, "track", [*argv, "--validate"])


@FUZZ
@given(data=st.data())
def test_reproduce_and_notebooks_arguments(files, run_homovis, data):
    out = _paths(files, "out", "a.png", "x.json").map(lambda v: [v])
    names = st.lists(st.one_of(st.sampled_from(controller_names()), TOKENS), max_size=3)
    reproduce = {
        "--out": out,
        "--controllers": names,
        "--quick": st.just([]),
        "--extended": st.just([]),
    }
    notebooks = {"--html": out, "--small": st.just([])}
    command = data.draw(st.sampled_from(["reproduce", "notebooks"]))
    argv = [command, *data.draw(_options(reproduce if command == "reproduce" else notebooks))]
    _check(run_homovis, command, [*argv, "--validate"])


def _mutated(record: dict, data) -> dict:
    """The record with entries removed, added and replaced by values of any type."""
    record = dict(record)
    anything = st.one_of(NUMBERS, st.text(max_size=5), st.none(), st.booleans(), st.just([1, 2]))
    for key in data.draw(st.lists(st.sampled_from(sorted(record)), unique=True, max_size=4)):
        if data.draw(st.booleans()):
            del record[key]
        else:
            record[key] = data.draw(anything)
    if data.draw(st.booleans()):
        record[data.draw(st.text(min_size=1, max_size=8))] = data.draw(anything)
    return record


@FUZZ
@given(data=st.data())
def test_settings_records(files, run_homovis, data):
    base = json.loads(json.dumps(SimulationSettings().describe(), default=str))
    record = _mutated(base, data)
    if data.draw(st.booleans()) and isinstance(record.get("controller"), dict):
        record["controller"] = _mutated(record["controller"], data)
    with contextlib.suppress(InputError):  # and nothing else
        settings_from_dict(record)
    path = files["out"] / "fuzzed.json"
    path.write_text(json.dumps(record, allow_nan=True))
    argv = ["simulate", "--start", "-5", "-15", "5", "--settings", str(path), "--validate"]
    _check(run_homovis, "simulate", argv)


@FUZZ
@given(data=st.data())
def test_settings_classes(data):
    settings_type = data.draw(st.sampled_from(list(BOUNDED_SETTINGS)))
    bounds = BOUNDED_SETTINGS[settings_type]
    names = data.draw(st.lists(st.sampled_from(sorted(bounds)), unique=True, min_size=1))
    anything = st.one_of(NUMBERS, st.text(max_size=4), st.none(), st.booleans())
    values = {name: data.draw(anything) for name in names}
    required = {f.name: 600.0 for f in fields(settings_type) if f.name in ("alpha_x", "alpha_y")}
    try:
        made = settings_type(**{**required, **values})
    except InputError:
        return
    for name, (low, high) in bounds.items():  # what was accepted lies within its bounds
        value = getattr(made, name)
        if value is None and name in MAY_BE_NONE:
            continue
        assert not isinstance(value, (str, bool)) and math.isfinite(value), (name, value)
        assert low <= value <= high, (name, value)
