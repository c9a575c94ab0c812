"""Cameras from calibration files (OpenCV YAML/XML, ROS camera_info), the lens, measure --camera."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

pytest.importorskip("skimage")

from dataclasses import replace  # noqa: E402

from homovis.cli.main import build_parser, main, simulation_settings  # noqa: E402
from homovis.controllers.registry import make_controller  # noqa: E402
from homovis.core.validation import InputError  # noqa: E402
from homovis.experiments import closed_loop as loops  # noqa: E402
from homovis.experiments.lens import LENS, POSES, WAYS, lens_errors, lens_image  # noqa: E402
from homovis.experiments.tracking import errors  # noqa: E402
from homovis.generated.statuses import TrackState  # noqa: E402
from homovis.images.calibration import Lens, load_lens  # noqa: E402
from homovis.images.rendering import PixelMap, default_world, render  # noqa: E402
from homovis.model.camera import Camera  # noqa: E402
from homovis.model.scene import Plane  # noqa: E402
from homovis.model.truth import homography_of_pose  # noqa: E402
from homovis.sim.settings_io import settings_from_dict, settings_json  # noqa: E402
from homovis.sim.simulation import SimulationSettings, measurement_source, simulate  # noqa: E402

# The lens (k1 = -0.3, k2 = 0.1), non-square pixels and an off-centre principal point
K = np.array([[600.0, 0.0, 323.5], [0.0, 630.0, 236.5], [0.0, 0.0, 1.0]])
DISTORTION = (-0.3, 0.1, 0.0, 0.0, 0.0)
ROS_FILE = """image_width: 640
image_height: 480
camera_name: front
camera_matrix:
  rows: 3
  cols: 3
  data: [{k}]
distortion_model: {model}
distortion_coefficients:
  rows: 1
  cols: {n}
  data: [{d}]
"""


def _ros(path, k=K, distortion=DISTORTION, model="plumb_bob"):
    text = ROS_FILE.format(
        k=", ".join(map(str, np.ravel(k))),
        model=model,
        n=len(distortion),
        d=", ".join(map(str, distortion)),
    )
    path.write_text(text)
    return path


def _opencv(path, k=K, distortion=DISTORTION):
    storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    storage.write("image_width", 640)
    storage.write("image_height", 480)
    storage.write("camera_matrix", np.asarray(k, float))
    storage.write("distortion_coefficients", np.asarray(distortion, float)[None])
    storage.release()
    return path


def _text(path, text: str):
    path.write_text(text)
    return path


def test_opencv_yaml_and_xml_and_ros_camera_info_give_the_same_lens(tmp_path):
    lenses = [
        load_lens(_opencv(tmp_path / "opencv.yaml")),
        load_lens(_opencv(tmp_path / "opencv.xml")),
        load_lens(_ros(tmp_path / "ros.yaml")),
    ]
    for lens in lenses:
        assert (lens.fx, lens.fy, lens.cx, lens.cy) == (600.0, 630.0, 323.5, 236.5)
        assert lens.distortion == DISTORTION and (lens.width, lens.height) == (640, 480)
        assert lens.model == "plumb_bob"
    rational = load_lens(
        _ros(tmp_path / "r.yaml", distortion=(0.1,) * 8, model="rational_polynomial")
    )
    assert rational.model == "rational_polynomial"


@pytest.mark.parametrize(
    ("write", "message"),
    [
        (lambda p: p, "no such calibration file"),
        (lambda p: _text(p, "a: [1, 2"), "not YAML"),
        (lambda p: _text(p, "image_width: 640\n"), "no camera_matrix"),
        (lambda p: _ros(p, k=[[600, 2, 320], [0, 600, 240], [0, 0, 1]]), "skew"),
        (lambda p: _ros(p, k=np.eye(2)), "rows x cols numbers"),
        (lambda p: _opencv(p, k=np.eye(2)), "must be 3 x 3"),
        (lambda p: _ros(p, distortion=(0.1, 0.2, 0.3)), "plumb_bob takes"),
        (lambda p: _ros(p, model="fisheye"), "distortion_model must be one of"),
        (lambda p: _ros(p, k=[[600, 0, 900], [0, 600, 240], [0, 0, 1]]), "cx must lie in"),
        (lambda p: _ros(p, k=[[-600, 0, 320], [0, 600, 240], [0, 0, 1]]), "fx must be in"),
        (lambda p: _opencv(p, distortion=(0.1,) * 14), "distortion must have"),
        (lambda p: _opencv(p, distortion=(1e6, 0, 0, 0, 0)), "finite and within"),
    ],
)
def test_a_bad_calibration_file_names_itself_and_what_is_wrong(tmp_path, write, message):
    path = write(tmp_path / "camera.yaml")
    with pytest.raises(InputError, match=message) as raised:
        load_lens(path)
    assert "camera.yaml" in str(raised.value)


def test_through_a_distorting_lens_the_calibration_keeps_the_undistorted_accuracy():
    found = lens_errors()
    undistorted, calibrated, ignored = (np.array(list(found[way].values())) for way in WAYS)
    assert (calibrated <= 1.5 * undistorted).all(), found
    # without the file the lens costs pixels in h13 and a third of a degree in phi
    assert ignored[0] > 20 * undistorted[0] and ignored[2] > 10 * undistorted[2], found


def test_a_rendered_loop_sees_through_the_lens_what_its_ideal_camera_sees():
    """The rendered source draws what the lens takes (through ``Lens.distort_map``) and
    rectifies it: the ideal camera's view up to resampling and noise.  Mean |difference| over
    the interior 2.8 grey levels (2026-12-18); 18 when the lens image was drawn by the
    pinhole with f_y (its rows 5 % off)."""
    settings = SimulationSettings(
        controller=make_controller("extended", alpha_x=LENS.fx),
        measurement="rendered",
        lens=LENS,
        duration_s=1.0,
    )
    source = measurement_source(settings, settings.scene(), (0,))
    seen = source.target_images[0].astype(float)
    ideal = lens_image(LENS.ideal_camera(), np.zeros(3), 0).astype(float)
    assert np.abs(seen - ideal)[40:440, 40:600].mean() < 4.0


def test_drawing_through_a_pixel_map_draws_what_the_map_points_at():
    """An identity map draws the camera's own image, a shifted one the shifted image (to a
    grey level, but for one pixel in 300 000 at a texture's edge); bad maps are refused."""
    camera = LENS.ideal_camera()
    world = default_world(Plane())
    rows, columns = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float32)
    for pose in ([0.0, 0.0, 0.0], [-5.0, -15.0, 0.087], [3.0, -6.0, -0.4]):
        plain = render(world, camera, np.array(pose), grayscale=True).astype(int)
        for shift in ((0, 0), (3, -2)):
            mapped = PixelMap(columns + shift[0], rows + shift[1])
            drawn = render(world, camera, np.array(pose), grayscale=True, pixel_map=mapped)
            seen = drawn.astype(int)[2:, :-3] if shift != (0, 0) else drawn.astype(int)
            expected = plain[:-2, 3:] if shift != (0, 0) else plain
            assert np.mean(np.abs(seen - expected) > 1) < 1e-5
    with pytest.raises(InputError, match="one shape"):
        PixelMap(columns, rows[:10])
    with pytest.raises(InputError, match="finite"):
        PixelMap(np.full_like(columns, np.nan), rows)
    with pytest.raises(InputError, match="pixel_map is for"):
        render(world, camera, np.zeros(3), pixel_map=PixelMap(columns[:10], rows[:10]))


def test_rectifying_an_ideal_camera_changes_nothing():
    lens = Lens(600.0, 600.0, 319.5, 239.5, (), 640, 480)
    image = np.arange(640 * 480, dtype=np.uint32).reshape(480, 640).astype(np.uint8)
    assert lens.is_ideal and lens.rectify(image) is not None
    np.testing.assert_array_equal(lens.rectify(image), image)
    with pytest.raises(InputError, match="is for 640 x 480 px"):
        lens.rectify(image[:100])


def test_measure_with_a_camera_file_says_which_camera_it_used(tmp_path):
    camera, paths = LENS.ideal_camera(), []
    for name, pose, seed in (("t.png", (0.0, 0.0, 0.0), 0), ("c.png", POSES[0], 1)):
        cv2.imwrite(str(tmp_path / name), lens_image(camera, pose, seed, LENS))
        paths.append(str(tmp_path / name))
    calibration, out = _ros(tmp_path / "camera.yaml"), tmp_path / "record.json"
    assert main(["measure", *paths, "--camera", str(calibration), "--json", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["alpha_x_px"] == 600.0 and record["principal_point_px"] == [323.5, 236.5]
    assert record["camera"]["distortion_model"] == "plumb_bob"
    assert record["camera"]["fy_px"] == 630.0 and record["camera"]["source"] == str(calibration)
    assert len(record["epipole_current"]) == 3 and len(record["epipole_target"]) == 3
    truth = homography_of_pose(POSES[:1], Camera(600.0, 600.0), Plane())[0]
    assert abs(record["h13"] - truth[0, 2]) < 0.1


def test_measure_refuses_a_camera_file_beside_typed_intrinsics_and_bad_files(tmp_path, capsys):
    image = tmp_path / "t.png"
    cv2.imwrite(str(image), np.zeros((480, 640), np.uint8))
    camera = _ros(tmp_path / "camera.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("camera_matrix: 3\n")
    small = _ros(tmp_path / "small.yaml")
    small.write_text(small.read_text().replace("image_width: 640", "image_width: 700"))
    cases = {
        ("--camera", str(camera), "--alpha-x", "700"): "drop --alpha-x",
        ("--camera", str(broken)): "camera_matrix must be a mapping",
        ("--camera", str(tmp_path / "none.yaml")): "no such calibration file",
        ("--camera", str(small)): "is for 700 x 480 px",
    }
    for options, message in cases.items():
        assert main(["measure", str(image), str(image), *options]) == 2
        error = capsys.readouterr().err
        assert message in error and len(error.strip().splitlines()) == 1, error


# --- homovis simulate --measurement rendered --camera FILE -----------------------------------

TARGETS = {"h13_px": 0.1, "h33": 3e-4, "phi_deg": 0.05, "phi_t_deg": 0.3}  # issue 29's medians


def test_a_rendered_loop_through_a_distorting_lens_measures_to_the_targets(tmp_path):
    """20 s of ``extended`` from the start of Fig. 4, tracker on, each frame through LENS
    (k1 = -0.3, k2 = 0.1, f_y = 630 px, the principal point off centre) and rectified with
    it: the medians of the errors against the truth are within issue 29's targets (one run
    of 2026-12-18: h13 0.023 px, h33 1.5e-4, phi 0.018 deg, phi_t 0.055 deg; without the
    rectification the median h13 error is 1.75 px). The command line gives the same
    settings."""
    controller = make_controller("extended", alpha_x=LENS.fx)
    settings = SimulationSettings(
        controller=controller, measurement="rendered", duration_s=20.0, lens=LENS
    )
    assert settings.camera == LENS.rectified_camera()  # set from the lens
    run = simulate(np.asarray(loops.FIG4_START), settings)
    assert (run.front_end["track_state"][1:, 0] == TrackState.TRACKED).mean() > 0.95
    for name, value in errors(run).items():
        assert np.nanmedian(value) <= TARGETS[name], (name, np.nanmedian(value))
    calibration = _ros(tmp_path / "camera.yaml")
    given = ["simulate", "--start", "-5", "-15", "5", "--measurement", "rendered"]
    given += ["--controller", "extended", "--camera", str(calibration)]
    parsed = simulation_settings(build_parser().parse_args(given))
    assert parsed.lens == replace(LENS, source=str(calibration))
    assert parsed.camera == settings.camera
    assert parsed.controller.alpha_x == LENS.fx  # the controller assumes the calibrated f_x
    assert settings_from_dict(json.loads(settings_json(parsed))) == parsed  # the record has it


def test_a_lens_needs_rendered_images_and_its_own_camera(tmp_path, capsys):
    with pytest.raises(InputError, match="lens .* needs measurement='rendered'"):
        SimulationSettings(measurement="image", lens=LENS)
    with pytest.raises(InputError, match="camera and lens disagree"):
        SimulationSettings(measurement="rendered", lens=LENS, camera=Camera(700.0, 700.0))
    calibration = _ros(tmp_path / "camera.yaml")
    start = ["simulate", "--start", "-5", "-15", "5", "--camera", str(calibration)]
    for options, message in {
        (): "needs measurement='rendered'",
        ("--measurement", "rendered", "--focal-length", "8"): "not with --focal-length",
    }.items():
        assert main([*start, *options]) == 2
        error = capsys.readouterr().err
        assert message in error and len(error.strip().splitlines()) == 1, error


def test_a_lens_takes_its_coefficients_as_a_list_too():
    listed = replace(LENS, distortion=list(LENS.distortion))
    assert listed == LENS and isinstance(listed.distortion, tuple)
    with pytest.raises(InputError, match="distortion must be a list of coefficients"):
        replace(LENS, distortion=0.3)
