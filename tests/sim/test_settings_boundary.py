"""Settings and starts at the Python boundary: typed, bounded, refused with the parameter's
name before any work (issue 28, points 3, 4 and 6)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import homovis as hv
from homovis.core.validation import InputError
from homovis.experiments.settings_bounds import BOUNDED_SETTINGS, bound_row
from homovis.sim.simulation import BOUNDS, SimulationSettings, simulate


@pytest.mark.parametrize(
    ("field", "value"),
    [("sigma_px", "0.3"), ("duration_s", True), ("seed", 1.5), ("plane_points", "100")],
)
def test_a_setting_of_the_wrong_type_is_refused_at_construction(field, value):
    with pytest.raises(InputError, match=field):
        SimulationSettings(**{field: value})


@pytest.mark.parametrize("field", sorted(BOUNDS))
def test_every_bounded_setting_refuses_a_value_past_its_bound(field):
    low, high = BOUNDS[field]
    with pytest.raises(InputError, match=field):
        SimulationSettings(**{field: high * 10 + 1 if high else -1})
    if low > 0:
        with pytest.raises(InputError, match=field):
            SimulationSettings(**{field: low / 10})


def test_too_many_frames_is_refused_before_the_run():
    with pytest.raises(InputError, match="frames"):
        SimulationSettings(duration_s=1e5, period_s=1e-3)  # each allowed, 1e8 frames not


def test_settings_given_as_a_dict_get_a_clear_error():
    with pytest.raises(InputError, match="SimulationSettings"):
        simulate([-5.0, -15.0, 0.1], {"seed": 1})  # type: ignore[arg-type]


@pytest.mark.parametrize("start", [["a", "b", "c"], [1e300, -15.0, 0.0], [-5.0, 5e4, 0.0]])
def test_a_start_that_is_not_a_pose_in_the_field_is_refused(start):
    with pytest.raises(InputError, match="starts"):
        simulate(start, SimulationSettings(measurement="exact", duration_s=1.0))


def test_plot_run_of_nothing_is_an_input_error():
    with pytest.raises(InputError, match="result"):
        hv.plot_run(None)  # type: ignore[arg-type]


def test_a_start_beside_the_target_leaks_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = simulate(
            np.array([1.0, 0.0, 0.0]), SimulationSettings(measurement="exact", duration_s=0.5)
        )
    assert np.isfinite(result.pose).all()


def test_the_bounds_are_documented_on_the_reliability_page_and_in_the_help(capsys):
    from pathlib import Path

    from homovis.cli.main import main

    page = (Path(__file__).resolve().parents[2] / "docs" / "reliability.md").read_text()
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name, (low, high) in BOUNDS.items():
        assert f"{name} in [{low:.10g}, {high:.10g}]" in text
    for settings_type, bounds in BOUNDED_SETTINGS.items():
        for name, bound in bounds.items():
            assert bound_row(settings_type, name, bound) in page
