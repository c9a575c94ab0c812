"""The real-image front end on rendered images: the renderer's geometry, the measurement of
rendered pairs, a pure rotation, 30 % wrong matches, bad input, a short rendered loop."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

pytest.importorskip("skimage")

from homovis.experiments.rendered import TARGETS, accuracy_poses, pair_errors, summary  # noqa: E402
from homovis.generated.statuses import Status  # noqa: E402
from homovis.images.pair import detect, match, measure_images, measure_matches  # noqa: E402
from homovis.images.plane_alignment import CELL_PX, CORNERS_PER_CELL, refine  # noqa: E402
from homovis.images.rendering import default_world, face_labels, render  # noqa: E402
from homovis.model.camera import Camera  # noqa: E402
from homovis.model.truth import homography_of_pose, target_bearing  # noqa: E402
from homovis.sim.simulation import SimulationSettings, simulate  # noqa: E402

CAMERA = Camera.from_focal_length()
WORLD = default_world()
CENTRE = np.array([(CAMERA.width - 1) / 2, (CAMERA.height - 1) / 2])
# Twice the accuracy the front end is to reach at the median of the field of work (issue 18).
BOUNDS = {"h13": 0.6, "h33": 1e-3, "phi_deg": 0.2, "phi_t_deg": 0.6}


@pytest.fixture(scope="module")
def target_image() -> np.ndarray:
    return render(WORLD, CAMERA, np.zeros(3))


def _pose(x: float, z: float, phi_deg: float) -> np.ndarray:
    return np.array([x, z, np.radians(phi_deg)])


def _errors(result, pose: np.ndarray) -> dict:
    truth = homography_of_pose(pose, CAMERA, WORLD.plane)
    with np.errstate(invalid="ignore"):  # at the target itself the bearing is 0 / 0
        bearing = target_bearing(pose)
    return {
        "h13": abs(result.h13 - truth[0, 2]),
        "h33": abs(result.h33 - truth[2, 2]),
        "phi_deg": abs(np.degrees(result.phi - pose[2])),
        "phi_t_deg": abs(np.degrees(result.phi_t - bearing)),
    }


def _array_homography(pose: np.ndarray) -> np.ndarray:
    """The plane's homography in array coordinates (target -> current)."""
    shift = np.array([[1.0, 0.0, CENTRE[0]], [0.0, 1.0, CENTRE[1]], [0.0, 0.0, 1.0]])
    return shift @ homography_of_pose(pose, CAMERA, WORLD.plane) @ np.linalg.inv(shift)


def test_the_rendered_plane_moves_by_its_homography(target_image):
    """Warping the target image by the plane's H (eq. 3) reproduces the current image on the
    plane's pixels; a homography 3 px off does not (the check can fail)."""
    pose = _pose(-3.0, -4.0, 10.0)
    current = cv2.cvtColor(render(WORLD, CAMERA, pose), cv2.COLOR_RGB2GRAY).astype(float)
    target = cv2.cvtColor(target_image, cv2.COLOR_RGB2GRAY)
    plane_in_both = (face_labels(WORLD, CAMERA, pose) == 0) & (
        cv2.warpPerspective(
            (face_labels(WORLD, CAMERA, np.zeros(3)) == 0).astype(np.uint8),
            _array_homography(pose),
            (CAMERA.width, CAMERA.height),
            flags=cv2.INTER_NEAREST,
        )
        > 0
    )
    assert plane_in_both.mean() > 0.2  # enough of the plane seen in both to compare
    size = (CAMERA.width, CAMERA.height)

    def difference(H: np.ndarray) -> float:
        warped = cv2.warpPerspective(target, H, size, flags=cv2.INTER_LINEAR).astype(float)
        return float(np.mean(np.abs(warped - current)[plane_in_both]))

    shifted = np.array([[1.0, 0.0, 3.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    exact, wrong = (
        difference(_array_homography(pose)),
        difference(shifted @ _array_homography(pose)),
    )
    assert exact < 3.0  # grey levels: resampling only
    assert wrong > 3 * exact


@pytest.mark.parametrize("pose", [(-3.0, -4.0, 10.0), (2.0, -8.0, -11.0), (-5.0, -15.0, 5.0)])
def test_rendered_pairs_are_classified_and_measured(target_image, pose):
    """h13, h33, phi and phi_t within twice the median targets."""
    pose = _pose(*pose)
    result = measure_images(target_image, render(WORLD, CAMERA, pose))
    assert result.status == Status.OK
    errors = _errors(result, pose)
    assert all(errors[name] <= BOUNDS[name] for name in BOUNDS), errors
    labels = face_labels(WORLD, CAMERA, pose)[
        np.rint(result.matches.current_px[:, 1]).astype(int),
        np.rint(result.matches.current_px[:, 0]).astype(int),
    ]
    assert np.mean(labels[result.matches.plane] == 0) > 0.97  # plane matches are on the plane
    assert np.mean(labels[result.matches.parallax] > 0) > 0.9  # parallax ones on the panels


@pytest.fixture(scope="module")
def field_of_work_summary():
    """12 poses of the accuracy set (every 53rd: every heading of the grid sampled)."""
    return summary(pair_errors(accuracy_poses()[::53]))


def test_medians_meet_the_targets(field_of_work_summary):
    """On these 10 pairs: h33 1.2e-3, h13 0.27 px at the median from the matches alone
    (``align=False``, the front end before the plane alignment); 1.3e-4 and 0.027 px aligned."""
    s = field_of_work_summary
    assert s["in_field_of_work"] >= 8
    for name in TARGETS:
        assert s[f"{name}_median"] <= TARGETS[name], (name, s)


def test_the_plane_alignment_brings_an_h_pixels_off_to_hundredths(target_image):
    """From H 1.5 px off in h13 and 0.3 % in h33, the corners tracked in the warped image give
    it back to 0.016 px and 7e-5 (measured on these two poses); the bounds are twice that."""
    target = detect(target_image)
    for pose in (_pose(-5.0, -15.0, 5.0), _pose(2.0, -8.0, -11.0)):
        truth = homography_of_pose(pose, CAMERA, WORLD.plane)
        start = truth + np.array(
            [[0.0, 0.0, 1.5], [0.0, 0.0, 0.0], [0.0, 0.0, 0.003 * truth[2, 2]]]
        )
        current = detect(render(WORLD, CAMERA, pose))
        aligned = refine(target.image, current.image, target.corners, CENTRE, start)
        assert aligned is not None and aligned.count >= 100
        assert abs(aligned.H[0, 2] - truth[0, 2]) <= 0.03
        assert abs(aligned.H[2, 2] - truth[2, 2]) <= 1.5e-4


def test_target_corners_are_spread_over_the_image(target_image):
    """At most CORNERS_PER_CELL per cell, and most cells hold one: the textured panels do not
    take the corners the plane needs."""
    corners = detect(target_image).corners
    _, per_cell = np.unique(np.floor(corners / CELL_PX), axis=0, return_counts=True)
    assert per_cell.max() <= CORNERS_PER_CELL
    assert len(per_cell) >= 0.8 * (CAMERA.width // CELL_PX) * (CAMERA.height // CELL_PX)


def test_the_plane_is_the_consensus_whose_aligned_area_is_largest(target_image):
    """From (1.1, -20.6, 30 deg) the largest consensus of the matches is a panel and the
    matches alone (the area rule) keep it: h13 90 px off.  Refined on the images, the plane's
    candidate aligns the most of the view."""
    pose = _pose(1.1, -20.6, 30.0)
    current = render(WORLD, CAMERA, pose)
    alone = _errors(measure_images(target_image, current, align=False), pose)
    assert alone["h13"] > 10.0  # the check can fail: the matches alone choose the panel
    errors = _errors(measure_images(target_image, current), pose)
    # measured 0.26 px and 1.1e-3: a far, oblique pair, among the worst tenth for h33
    assert errors["h13"] <= BOUNDS["h13"] and errors["h33"] <= 2.2e-3, errors


def test_a_pure_rotation_gives_phi_from_the_trace_and_no_phi_t(target_image):
    pose = _pose(0.0, 0.0, 3.0)
    result = measure_images(target_image, render(WORLD, CAMERA, pose))
    assert result.status == Status.PHI_T_HELD
    assert np.isnan(result.phi_t)
    errors = _errors(result, pose)
    assert errors["phi_deg"] < 0.3  # the trace is ill-conditioned near 0: 0.14 deg measured
    assert errors["h13"] <= BOUNDS["h13"] and errors["h33"] <= BOUNDS["h33"]


def test_thirty_percent_wrong_matches_change_little(target_image):
    pose = _pose(2.0, -8.0, -11.0)
    current = render(WORLD, CAMERA, pose)
    matches = match(detect(target_image), detect(current))
    clean = measure_matches(matches, 600.0, CENTRE)
    rng = np.random.default_rng(0)
    wrong = rng.random(len(matches.current_px)) < 0.3
    corrupted = matches.current_px.copy()
    corrupted[wrong] = rng.uniform([0, 0], [CAMERA.width - 1, CAMERA.height - 1], (wrong.sum(), 2))
    spoiled = measure_matches(
        type(matches)(matches.target_px, corrupted, matches.plane, matches.parallax), 600.0, CENTRE
    )
    assert spoiled.status == Status.OK
    assert spoiled.matches.rejected[wrong].mean() > 0.9  # the wrong ones are rejected
    for name, bound in BOUNDS.items():
        assert _errors(spoiled, pose)[name] <= bound, (
            name,
            _errors(spoiled, pose),
            _errors(clean, pose),
        )


def _measure_cli(*arguments: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "homovis.cli.main", "measure", *arguments]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def test_measure_cli_rejects_bad_images_in_one_line(tmp_path, target_image):
    good = tmp_path / "target.png"
    cv2.imwrite(str(good), target_image[..., ::-1])
    small, blank, text = tmp_path / "small.png", tmp_path / "blank.png", tmp_path / "text.png"
    cv2.imwrite(str(small), np.zeros((100, 120), np.uint8))
    cv2.imwrite(str(blank), np.zeros((480, 640), np.uint8))
    text.write_text("not an image")
    cases = {
        (str(tmp_path / "missing.png"), str(good)): "no such image file",
        (str(text), str(good)): "not an image",
        (str(small), str(good)): "same size",
        (str(blank), str(blank)): "no features",
    }
    for (first, second), message in cases.items():
        done = _measure_cli(first, second)
        assert done.returncode == 2, done.stderr
        assert message in done.stderr and "Traceback" not in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1


def test_a_short_rendered_loop_measures_what_the_camera_sees():
    settings = SimulationSettings(measurement="rendered", duration_s=4.0)
    result = simulate(np.array([-3.0, -4.0, np.radians(10.0)]), settings)
    truth = homography_of_pose(result.pose, CAMERA, WORLD.plane)
    assert len(result.t) <= 50
    assert np.all(result.status == Status.OK)
    assert np.median(np.abs(result.h13 - truth[..., 0, 2])) <= BOUNDS["h13"]
    assert np.median(np.abs(result.h33 - truth[..., 2, 2])) <= BOUNDS["h33"]
    phi_t_error = np.degrees(result.phi_t_measured - target_bearing(result.pose))
    assert np.median(np.abs(phi_t_error)) <= BOUNDS["phi_t_deg"]


def test_a_degenerate_frame_is_a_status_not_an_exception(target_image, monkeypatch):
    """Found in a rendered loop: the plane's matches on 3 distinct points made the DLT raise
    and ended the run.  Now duplicate matches are dropped, and a frame the estimators refuse
    is BAD_HOMOGRAPHY."""
    import homovis.images.pair as images
    from homovis.vision.homography import DegenerateMatchesError

    current = render(WORLD, CAMERA, _pose(2.0, -8.0, -11.0))
    matches = match(detect(target_image), detect(current))
    pairs = np.column_stack([matches.target_px, matches.current_px])
    assert len(np.unique(np.round(pairs, 3), axis=0)) == len(pairs)  # no duplicates left

    def refuse(*arguments, **options):
        raise DegenerateMatchesError("only 3 distinct points")

    monkeypatch.setattr(images, "measure", refuse)
    assert measure_matches(matches, 600.0, CENTRE).status == Status.BAD_HOMOGRAPHY


def test_the_extended_study_reports_each_configuration_with_its_verdicts():
    from homovis.experiments.rendered import PairError
    from homovis.experiments.sensitivity import QUICK
    from homovis.studies import rendered as rendered_study
    from homovis.studies.study import Config

    assert rendered_study.tasks(Config(QUICK, False)) == []
    calls = [
        (task.function, task.arguments)
        for task in rendered_study.tasks(Config(QUICK, False, extended=True))
    ]
    loops = 4 * len(rendered_study.LOOP_CONTROLLERS)  # the paper's starts, per controller
    assert len(calls) == len(rendered_study.CONFIGURATIONS) * rendered_study.CHUNKS + loops
    assert {arguments[-1] for _, arguments in calls[-loops:]} == {"published", "extended"}

    def row(error: float) -> PairError:
        errors = {"h13_px": error, "h33": error * 1e-3, "phi_deg": error / 3, "phi_t_deg": error}
        return PairError(_pose(1.0, -10.0, 0.0), "ok", 10.0, 0.1, errors, (50, 20, 3))

    good, bad = [row(0.1)], [row(1.0)]  # within every target / beyond them
    results = [good, good, good, good, bad, bad, bad, bad, good, good, good, good]
    loop = {"start": "(x)", "final_position_error_cm": 1.0, "converged": True}
    sections = rendered_study.sections(
        results + [loop] * loops, Config(QUICK, False, extended=True)
    )
    table = sections[0].rows
    assert [r["configuration"] for r in table] == list(rendered_study.CONFIGURATIONS)
    assert "(met)" in table[0]["h13_px median / p90"]
    assert "(missed)" in table[1]["h13_px median / p90"]
    assert len(sections[1].rows) == loops


def test_an_oblique_view_takes_the_plane_not_the_panel_with_the_most_matches(target_image):
    """From (5, -15, 35 deg) the largest consensus is a panel plus a few plane points (the
    paper's law then ran away on rendered images); the plane covers twice its area."""
    pose = _pose(5.0, -15.0, 35.0)
    result = measure_images(target_image, render(WORLD, CAMERA, pose))
    errors = _errors(result, pose)
    assert errors["h13"] <= BOUNDS["h13"] and errors["h33"] <= BOUNDS["h33"], errors


def test_measure_cli_writes_the_record_as_strict_json(tmp_path, target_image):
    import json

    target, current = tmp_path / "target.png", tmp_path / "current.png"
    cv2.imwrite(str(target), target_image[..., ::-1])
    cv2.imwrite(str(current), render(WORLD, CAMERA, _pose(0.0, 0.0, 3.0))[..., ::-1])
    from homovis.cli.boundary import EXIT_CODES

    held = EXIT_CODES["measure"]["H, h13, h33 and phi measured, phi_t not (no parallax)"]
    done = _measure_cli(str(target), str(current), "--json", str(tmp_path / "r.json"))
    assert done.returncode == held, done.stderr  # a pure rotation: no parallax, no phi_t
    record = json.loads((tmp_path / "r.json").read_text())
    keys = {"h13", "h33", "phi_deg", "phi_t_deg", "H", "status", "plane_matches"}
    assert keys | {"parallax_matches", "rejected_matches"} <= set(record)
    assert record["status"] == "phi_t_held" and record["phi_t_deg"] is None  # a pure rotation
    assert np.asarray(record["H"]).shape == (3, 3) and record["H"][1][1] == 1.0
    assert record["aligned_corners"] >= 100  # H refined on the images by default
    plain = tmp_path / "plain.json"
    done = _measure_cli(str(target), str(current), "--no-align", "--json", str(plain))
    assert done.returncode == held and json.loads(plain.read_text())["aligned_corners"] == 0


def test_a_record_without_h_is_written_with_nulls_not_nan():
    from homovis.cli.camera_options import strict

    nan = float("nan")
    assert strict({"H": [[nan, 1.0]], "phi_t_deg": nan, "status": "x"}) == {
        "H": [[None, 1.0]],
        "phi_t_deg": None,
        "status": "x",
    }
