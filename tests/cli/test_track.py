"""``homovis track``: a folder, a video, the records, the commands, bad input."""

from __future__ import annotations

import csv
import json

import cv2
import numpy as np
import pytest

pytest.importorskip("skimage")

from homovis.cli.main import main  # noqa: E402
from homovis.images.rendering import default_world, render  # noqa: E402
from homovis.model.camera import Camera  # noqa: E402
from homovis.model.scene import Plane  # noqa: E402
from homovis.model.truth import homography_of_pose  # noqa: E402

CAMERA, PLANE = Camera(600.0, 600.0), Plane()
FRAMES = 12
POSES = np.array([[-3.0 + 0.03 * k, -10.0 + 0.1 * k, 0.15 - 0.002 * k] for k in range(FRAMES)])


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    """A rendered target, the same sequence as a folder of PNGs, as a lossless video and as
    a lossy one (Motion JPEG, OpenCV's default quality)."""
    root = tmp_path_factory.mktemp("sequence")
    world, rng = default_world(PLANE), np.random.default_rng(0)
    cv2.imwrite(str(root / "target.png"), render(world, CAMERA, np.zeros(3), 0.5, 1.0, rng, True))
    (root / "frames").mkdir()
    videos = [
        cv2.VideoWriter(str(root / name), cv2.VideoWriter_fourcc(*codec), 10, (640, 480), False)
        for name, codec in (("run.avi", "FFV1"), ("lossy.avi", "MJPG"))
    ]
    for k, pose in enumerate(POSES):
        image = render(world, CAMERA, pose, 0.5, 1.0, rng, True)
        cv2.imwrite(str(root / "frames" / f"{k:04d}.png"), image)
        for video in videos:
            video.write(image)
    for video in videos:
        video.release()
    return root


def _records(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_folder_and_a_lossless_video_of_it_give_the_same_records(sequence, tmp_path):
    target = str(sequence / "target.png")
    assert (
        main(["track", target, str(sequence / "frames"), "--out", str(tmp_path / "a.jsonl")]) == 0
    )
    assert (
        main(["track", target, str(sequence / "run.avi"), "--out", str(tmp_path / "b.jsonl")]) == 0
    )
    folder, video = _records(tmp_path / "a.jsonl"), _records(tmp_path / "b.jsonl")
    stamps = [[r.pop("stamp_s") for r in records] for records in (folder, video)]
    assert len(folder) == FRAMES and folder == video  # FFV1 is lossless: not one bit differs
    # the folder's stamps are i / fps, the video's its container's milliseconds / 1000
    assert stamps[0] == pytest.approx(stamps[1], abs=1e-12)
    assert stamps[0] == pytest.approx(np.arange(FRAMES) / 10.0)


def test_a_lossy_video_is_measured_within_the_codecs_loss(sequence, tmp_path):
    """Motion JPEG (PSNR about 40 dB): median errors against the truth on this sequence
    h13 0.0146 px and h33 1.5e-4 (the folder's: 0.0141 px, 7.4e-5; 2026-12-18)."""
    target = str(sequence / "target.png")
    for source, out in (("frames", "a.jsonl"), ("lossy.avi", "b.jsonl")):
        assert main(["track", target, str(sequence / source), "--out", str(tmp_path / out)]) == 0
    folder, video = _records(tmp_path / "a.jsonl"), _records(tmp_path / "b.jsonl")
    assert [r["h13"] for r in folder] != [r["h13"] for r in video]  # the codec did lose
    assert all(r["track_state"] in ("detected", "tracked") for r in video)
    truth = homography_of_pose(POSES, CAMERA, PLANE)
    h13 = np.abs(np.array([r["h13"] for r in video]) - truth[:, 0, 2])
    h33 = np.abs(np.array([r["h33"] for r in video]) - truth[:, 2, 2])
    assert np.median(h13) <= 0.03 and np.median(h33) <= 3e-4


def test_every_frame_is_measured_and_commanded(sequence, tmp_path, capsys):
    out = tmp_path / "run.jsonl"
    argv = ["track", str(sequence / "target.png"), str(sequence / "frames"), "--out", str(out)]
    assert main(argv) == 0
    assert f"{FRAMES} frames in" in capsys.readouterr().out
    records = _records(out)
    truth = homography_of_pose(POSES, CAMERA, PLANE)
    assert [r["frame"] for r in records] == list(range(FRAMES))
    assert records[0]["track_state"] == "detected"
    assert {r["track_state"] for r in records[1:]} == {"tracked"}
    # the tracker's whole record is in each frame's (TrackRecord.record)
    assert all(r["redetect_cause"] == "none" and not r["adopted_detection"] for r in records)
    assert all(r["inliers"] >= 30 and r["residual_px"] < 0.5 for r in records[1:])
    h13_error = np.abs([r["h13"] for r in records] - truth[:, 0, 2])
    assert np.median(h13_error) < 0.1, h13_error  # the tracker's target on rendered loops
    assert all(r["status"] == "ok" and r["command_status"] == "ok" for r in records)
    speeds = np.array([r["v_m_s"] for r in records])
    assert np.all(np.isfinite(speeds)) and np.all(speeds > 0)  # 10 m ahead: driving forward
    assert records[0]["alpha_x_px"] == 600.0 and records[0]["camera"] is None


def test_the_observer_filters_what_the_controller_acts_on(sequence, tmp_path):
    target, frames = str(sequence / "target.png"), str(sequence / "frames")
    plain, filtered = tmp_path / "plain.jsonl", tmp_path / "ekf.jsonl"
    assert main(["track", target, frames, "--out", str(plain)]) == 0
    assert main(["track", target, frames, "--out", str(filtered), "--observer", "ekf"]) == 0
    raw, ekf = _records(plain), _records(filtered)
    assert [r["h13"] for r in raw] == [r["h13"] for r in ekf]  # the records keep the measurement
    assert "observer_nis" not in raw[0] and ekf[0]["observer_c_s_per_m"] < 0
    assert all(r["observer_nis"] is not None for r in ekf[1:])  # (strict JSON: NaN is null)
    v_raw, v_ekf = (np.array([r["v_m_s"] for r in records]) for records in (raw, ekf))
    assert not np.array_equal(v_raw, v_ekf) and np.all(np.isfinite(v_ekf))
    np.testing.assert_allclose(v_ekf, v_raw, rtol=0.2)  # a filter, not another controller


def test_csv_holds_the_same_numbers_as_json_lines(sequence, tmp_path):
    target, frames = str(sequence / "target.png"), str(sequence / "frames")
    assert main(["track", target, frames, "--out", str(tmp_path / "r.csv")]) == 0
    assert main(["track", target, frames, "--out", str(tmp_path / "r.jsonl")]) == 0
    with (tmp_path / "r.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    records = _records(tmp_path / "r.jsonl")
    assert len(rows) == len(records) == FRAMES
    for row, record in zip(rows, records, strict=True):
        assert float(row["h13"]) == record["h13"] and float(row["H33"]) == record["H"][2][2]
        assert float(row["omega_deg_s"]) == record["omega_deg_s"]
        assert float(row["epipole_current_2"]) == record["epipole_current"][2]
        assert row["track_state"] == record["track_state"]


def test_the_detection_front_end_detects_every_frame(sequence, tmp_path):
    frames = tmp_path / "two"
    frames.mkdir()
    for k in range(2):
        (frames / f"{k}.png").write_bytes((sequence / "frames" / f"{k:04d}.png").read_bytes())
    out = tmp_path / "d.jsonl"
    argv = ["track", str(sequence / "target.png"), str(frames), "--front-end", "detect"]
    assert main([*argv, "--out", str(out)]) == 0
    assert [r["track_state"] for r in _records(out)] == ["detected", "detected"]


def test_bad_sources_and_options_exit_2_with_one_line(sequence, tmp_path, capsys):
    target = str(sequence / "target.png")
    (tmp_path / "empty").mkdir()
    (tmp_path / "broken.avi").write_text("not a video")
    small = tmp_path / "small"
    small.mkdir()
    cv2.imwrite(str(small / "0.png"), np.zeros((100, 120), np.uint8))
    frames = str(sequence / "frames")
    cases = {
        (target, str(tmp_path / "missing")): "no such folder, video file or device",
        (target, str(tmp_path / "empty")): "no images",
        (target, str(tmp_path / "broken.avi")): "not a video OpenCV can read",
        (target, str(small)): "the target image is 640 x 480 px, the sequence 120 x 100 px",
        (target, frames, "--out", str(tmp_path / "r.txt")): "not a format it writes",
        (target, frames, "--fps", "0"): "fps",
        (target, frames, "--controller", "pose-oracle"): "needs the true pose",
        (target, frames, "--alpha-x", "1e9"): "alpha_x",
        (target, frames, "--adopt-after", "-0.1"): "--adopt-after must be in [0.0, 10.0]",
    }
    for arguments, message in cases.items():
        assert main(["track", *arguments]) == 2, arguments
        error = capsys.readouterr().err
        assert message in error and len(error.strip().splitlines()) == 1, error
    assert main(["track", target, frames, "--validate"]) == 0


def test_adopt_after_reaches_the_tracker_in_frames_of_the_sequence(sequence, monkeypatch):
    from homovis.images import tracking

    made = []
    original = tracking.PlaneTracker.__init__

    def recording(self, *arguments, **keywords):
        original(self, *arguments, **keywords)
        made.append(self)

    monkeypatch.setattr(tracking.PlaneTracker, "__init__", recording)
    frames = str(sequence / "frames")
    argv = ["track", str(sequence / "target.png"), frames, "--fps", "20", "--adopt-after", "0.5"]
    assert main(argv) == 0
    assert made[-1].options.adopt_after_s == 0.5 and made[-1].adopt_frames == 10


def test_a_sequence_through_a_distorting_lens_is_read_with_its_calibration(sequence, tmp_path):
    from homovis.experiments.lens import LENS, lens_image

    camera = LENS.ideal_camera()
    (tmp_path / "frames").mkdir()
    cv2.imwrite(str(tmp_path / "target.png"), lens_image(camera, np.zeros(3), 0, LENS))
    for k, pose in enumerate(POSES[:4]):
        image = lens_image(camera, pose, k + 1, LENS)
        cv2.imwrite(str(tmp_path / "frames" / f"{k}.png"), image)
    calibration = tmp_path / "camera.yaml"
    calibration.write_text(
        "image_width: 640\nimage_height: 480\n"
        "camera_matrix: {rows: 3, cols: 3, data: [600, 0, 323.5, 0, 630, 236.5, 0, 0, 1]}\n"
        "distortion_model: plumb_bob\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [-0.3, 0.1, 0, 0, 0]}\n"
    )
    out = tmp_path / "run.jsonl"
    argv = ["track", str(tmp_path / "target.png"), str(tmp_path / "frames")]
    assert main([*argv, "--camera", str(calibration), "--out", str(out)]) == 0
    records = _records(out)
    truth = homography_of_pose(POSES[:4], CAMERA, PLANE)  # centred on the principal point
    assert np.median(np.abs([r["h13"] for r in records] - truth[:, 0, 2])) < 0.1
    assert records[0]["camera"]["distortion_model"] == "plumb_bob"
    assert records[0]["principal_point_px"] == [323.5, 236.5]


def _bag(path, sequence, storage: str, compressed: bool = False, topic: str = "/camera/image"):
    """The sequence as a ROS 2 bag of sensor_msgs Image (mono8) or CompressedImage (PNG)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    kind = "CompressedImage" if compressed else "Image"
    message_type = store.types[f"sensor_msgs/msg/{kind}"]
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connection = writer.add_connection(topic, message_type.__msgtype__, typestore=store)
        for k in range(FRAMES):
            image = cv2.imread(str(sequence / "frames" / f"{k:04d}.png"), cv2.IMREAD_GRAYSCALE)
            header = Header(Time(sec=k // 10, nanosec=(k % 10) * 100_000_000), "camera")
            if compressed:
                message = message_type(
                    header, "png", np.frombuffer(cv2.imencode(".png", image)[1], np.uint8)
                )
            else:
                message = message_type(header, 480, 640, "mono8", 0, 640, image.ravel())
            stamp = k * 100_000_000
            writer.write(connection, stamp, store.serialize_cdr(message, message_type.__msgtype__))
    return path


@pytest.mark.parametrize(
    ("storage", "compressed"), [("sqlite3", False), ("mcap", False), ("mcap", True)]
)
def test_a_ros2_bag_of_the_sequence_gives_the_folders_records(
    sequence, tmp_path, storage, compressed
):
    pytest.importorskip("rosbags")
    bag = _bag(tmp_path / "bag", sequence, storage, compressed)
    target = str(sequence / "target.png")
    assert (
        main(["track", target, str(sequence / "frames"), "--out", str(tmp_path / "a.jsonl")]) == 0
    )
    assert main(["track", target, str(bag), "--out", str(tmp_path / "b.jsonl")]) == 0
    folder, recorded = _records(tmp_path / "a.jsonl"), _records(tmp_path / "b.jsonl")
    stamps = [[r.pop("stamp_s") for r in records] for records in (folder, recorded)]
    assert folder == recorded  # lossless: mono8 or PNG
    assert stamps[0] == pytest.approx(stamps[1], abs=1e-9)


def test_a_bag_with_an_unknown_or_ambiguous_topic_exits_2(sequence, tmp_path, capsys):
    pytest.importorskip("rosbags")
    bag = _bag(tmp_path / "bag", sequence, "sqlite3")
    target = str(sequence / "target.png")
    assert main(["track", target, str(bag), "--topic", "/nope"]) == 2
    assert "no image topic '/nope'" in capsys.readouterr().err
    assert main(["track", target, str(sequence / "frames"), "--topic", "/camera/image"]) == 2
    assert "--topic is for ROS 2 bags" in capsys.readouterr().err
