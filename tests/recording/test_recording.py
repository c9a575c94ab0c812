"""Runs recorded as MCAP (``homovis simulate --record``): read back by two independent readers
(``mcap`` with ``mcap_ros2``'s decoder of the embedded ROS 2 definitions, and ``rosbags``),
every topic checked against the run's own record, and replayed by ``homovis track``."""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap")
pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from homovis.cli.main import main  # noqa: E402
from homovis.controllers.registry import make_controller  # noqa: E402
from homovis.core.angles import wrap_angle  # noqa: E402
from homovis.generated.statuses import Status  # noqa: E402
from homovis.images.calibration import Lens  # noqa: E402
from homovis.model.truth import camera_pose  # noqa: E402
from homovis.recording.ros_frames import ros_planar_pose  # noqa: E402
from homovis.recording.simulated import record_simulation  # noqa: E402
from homovis.recording.topics import TYPES  # noqa: E402
from homovis.sim.settings_io import settings_from_dict  # noqa: E402
from homovis.sim.simulation import SimulationSettings  # noqa: E402

START = np.array([-1.0, -10.0, np.radians(5.0)])
ONCE = ("/homovis/run", "/homovis/target_image", "/tf_static")
IMAGES = ("/camera/image_raw", "/camera/camera_info")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A 3 s rendered run (31 frames) of ``extended``, recorded."""
    path = tmp_path_factory.mktemp("recorded") / "run.mcap"
    settings = SimulationSettings(
        controller=make_controller("extended"), measurement="rendered", duration_s=3.0
    )
    return path, record_simulation(path, START, settings)


def _decoded(path: Path) -> dict[str, list]:
    """topic -> [(log time [ns], schema name, message encoding, decoded message)] by mcap."""
    topics = defaultdict(list)
    with path.open("rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            entry = (message.log_time, schema.name, channel.message_encoding, decoded)
            topics[channel.topic].append(entry)
    return topics


def test_every_topic_has_its_ros2_type_count_and_increasing_stamps(rendered):
    path, result = rendered
    topics = _decoded(path)
    frames = len(result.t)
    assert set(topics) == set(TYPES)
    for topic, entries in topics.items():
        assert {(name, encoding) for _, name, encoding, _ in entries} == {(TYPES[topic], "cdr")}
        assert len(entries) == (1 if topic in ONCE else frames), topic
        if topic not in ONCE:
            stamps = np.array([log_time for log_time, *_ in entries])
            np.testing.assert_array_equal(stamps, np.round(result.t * 1e9).astype(int))
    for topic in ("/camera/image_raw", "/odom", "/camera/camera_info"):
        for log_time, _, _, message in topics[topic]:  # header stamps = log times
            assert message.header.stamp.sec * 10**9 + message.header.stamp.nanosec == log_time


def test_the_pose_command_and_measurements_are_the_runs(rendered):
    path, result = rendered
    topics = _decoded(path)
    odometry = [m for *_, m in topics["/odom"]]
    planar = ros_planar_pose(result.pose[:, 0])
    position = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in odometry])
    np.testing.assert_allclose(position, planar[:, :2], rtol=0, atol=1e-12)
    quaternion = np.array(
        [[m.pose.pose.orientation.z, m.pose.pose.orientation.w] for m in odometry]
    )
    yaw = 2 * np.arctan2(quaternion[:, 0], quaternion[:, 1])
    np.testing.assert_allclose(wrap_angle(yaw - result.pose[:, 0, 2]), 0.0, atol=1e-12)
    twist = np.array([[m.linear.x, m.angular.z] for *_, m in topics["/cmd_vel"]])
    np.testing.assert_array_equal(twist, np.c_[result.v[:, 0], result.omega[:, 0]])
    # REP 103: base_link moves along its own x at yaw, and turns by +angular.z
    dt, heading = np.diff(result.t), yaw[:-1] + twist[:-1, 1] * np.diff(result.t) / 2
    moved = np.diff(position, axis=0)
    along = twist[:-1, 0] * dt * np.sinc(twist[:-1, 1] * dt / 2 / np.pi)
    np.testing.assert_allclose(
        moved, along[:, None] * np.c_[np.cos(heading), np.sin(heading)], atol=1e-9
    )
    np.testing.assert_allclose(wrap_angle(np.diff(yaw) - twist[:-1, 1] * dt), 0.0, atol=1e-9)
    measured = np.array([m.data for *_, m in topics["/homovis/measurement"]])
    series = ("h13", "h33", "phi_measured", "phi_t_measured", "h13_d", "h33_d")
    expected = np.stack([getattr(result, name)[:, 0] for name in series], 1)
    np.testing.assert_array_equal(measured, expected)  # NaN where phi_t was held, in both
    statuses = [m.data for *_, m in topics["/homovis/status"]]
    assert statuses == [Status(int(code)).name.lower() for code in result.status[:, 0]]
    H = np.array([m.data for *_, m in topics["/homovis/homography"]]).reshape(-1, 3, 3)  # noqa: N806
    assert np.allclose(H[:, 1, 1], 1.0) and np.allclose(H[:, 0, 2], result.h13[:, 0])


def test_the_description_gives_the_run_back(rendered):
    path, result = rendered
    ((_, _, _, message),) = _decoded(path)["/homovis/run"]
    run = json.loads(message.data)
    assert run["seed"] == result.seeds[0]
    assert run["start"] == pytest.approx(list(START), abs=0)
    assert settings_from_dict(run["settings"]) == result.settings


def test_rosbags_reads_what_mcap_reads(rendered):
    path, _ = rendered
    topics = _decoded(path)
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {topic: len(entries) for topic, entries in topics.items()}
        images = [c for c in reader.connections if c.topic == "/camera/image_raw"]
        for index, (connection, stamp, raw) in enumerate(reader.messages(connections=images)):
            image = reader.deserialize(raw, connection.msgtype)
            log_time, _, _, decoded = topics["/camera/image_raw"][index]
            assert stamp == log_time and image.encoding == decoded.encoding == "mono8"
            assert bytes(image.data) == bytes(decoded.data)


def test_track_replays_the_recorded_run_to_1e_9(rendered, tmp_path):
    path, result = rendered
    out = tmp_path / "replay.jsonl"
    argv = ["track", str(path), str(path), "--controller", "extended", "--out", str(out)]
    assert main(argv) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(rows) == len(result.t)
    replayed = np.array([[r["h13"], r["h33"], np.radians(r["phi_deg"])] for r in rows])
    expected = np.c_[result.h13[:, 0], result.h33[:, 0], result.phi_measured[:, 0]]
    np.testing.assert_allclose(replayed, expected, rtol=0, atol=1e-9)
    phi_t = np.array(
        [np.nan if r["phi_t_deg"] is None else np.radians(r["phi_t_deg"]) for r in rows]
    )
    np.testing.assert_allclose(phi_t, result.phi_t_measured[:, 0], rtol=0, atol=1e-9)
    command = np.array([[r["v_m_s"], np.radians(r["omega_deg_s"])] for r in rows])
    np.testing.assert_allclose(command, np.c_[result.v[:, 0], result.omega[:, 0]], atol=1e-9)
    # another seed draws other epipole hypotheses: the replay is not of the images alone
    other = tmp_path / "other.jsonl"
    assert main([*argv[:-1], str(other), "--seed", "1"]) == 0
    phi_t_other = [json.loads(line)["phi_t_deg"] for line in other.read_text().splitlines()]
    assert phi_t_other != [r["phi_t_deg"] for r in rows]


def test_a_run_through_a_lens_records_what_the_front_end_measured_and_replays(tmp_path):
    """simulate --camera FILE: the recorded images are the rectified ones and camera_info the
    rectified camera (f_x, the calibrated principal point, no distortion), so that
    ``homovis track`` on the recording measures what the run measured."""
    lens = Lens(600.0, 630.0, 323.5, 236.5, (-0.3, 0.1, 0.0, 0.0, 0.0), 640, 480)
    controller = make_controller("extended", alpha_x=lens.fx)
    settings = SimulationSettings(
        controller=controller, measurement="rendered", duration_s=2.0, lens=lens
    )
    path, out = tmp_path / "lens.mcap", tmp_path / "replay.jsonl"
    result = record_simulation(path, START, settings)
    assert main(["track", str(path), str(path), "--controller", "extended", "--out", str(out)]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert rows[0]["principal_point_px"] == [323.5, 236.5] and rows[0]["alpha_x_px"] == 600.0
    replayed = np.array([[r["h13"], r["h33"], np.radians(r["phi_deg"])] for r in rows])
    expected = np.c_[result.h13[:, 0], result.h33[:, 0], result.phi_measured[:, 0]]
    np.testing.assert_allclose(replayed, expected, rtol=0, atol=1e-9)


def test_the_tf_chain_puts_the_camera_where_the_model_has_it(tmp_path):
    offset = (0.5, 0.1)  # 0.5 m ahead of the axle, 0.1 m to the right
    settings = replace(
        SimulationSettings(measurement="exact", duration_s=2.0), camera_offset=offset
    )
    path = tmp_path / "offset.mcap"
    result = record_simulation(path, START, settings)
    topics = _decoded(path)
    assert not any(topic in topics for topic in IMAGES)  # no images without rendering
    ((_, _, _, static),) = topics["/tf_static"]
    mount = static.transforms[0]
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "camera_optical_frame")
    lever = np.array([mount.transform.translation.x, mount.transform.translation.y])
    # camera_pose is the camera from the target camera, which sits at the mount from odom
    camera = ros_planar_pose(camera_pose(result.pose[:, 0], offset))[:, :2] + lever
    for (_, _, _, moved), expected in zip(topics["/tf"], camera, strict=True):
        base = moved.transforms[0].transform
        yaw = 2 * np.arctan2(base.rotation.z, base.rotation.w)
        rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        at = np.array([base.translation.x, base.translation.y]) + rotation @ lever
        np.testing.assert_allclose(at, expected, atol=1e-12)
    q = mount.transform.rotation  # optical z (forward) is base_link x, optical x is -y
    x, y, z, w = q.x, q.y, q.z, q.w
    matrix = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(matrix @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(matrix @ [1, 0, 0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(matrix @ [0, 1, 0], [0, 0, -1], atol=1e-12)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--start", "-1", "-10", "0", "--record", "run.txt"], "--record: .txt"),
        (["simulate", "--start", "-1", "-10", "0", "--record", "missing/run.mcap"], "--record"),
        (["track", "a.png", "frames", "--record", "run.bag"], "--record: .bag"),
        (["track", "a.png", "frames", "--seed", "-1"], "--seed"),
        (["track", "plain.mcap", "frames"], "no target image"),
        (["track", "a.png", "broken.mcap"], "not a ROS 2 bag rosbags can read"),
    ],
)
def test_bad_recording_options_exit_2_with_one_line(
    rendered, tmp_path, monkeypatch, capsys, argv, message
):
    path, _ = rendered
    monkeypatch.chdir(tmp_path)
    (tmp_path / "frames").mkdir()
    from PIL import Image

    Image.fromarray(np.zeros((48, 64), np.uint8)).save(tmp_path / "a.png")
    Image.fromarray(np.zeros((48, 64), np.uint8)).save(tmp_path / "frames" / "0.png")
    (tmp_path / "broken.mcap").write_text("not an MCAP file")
    plain = tmp_path / "plain.mcap"  # a recording without a target image: an exact run
    record_simulation(plain, START, SimulationSettings(measurement="exact", duration_s=0.2))
    assert main(argv) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and message in error[0], error


def test_an_error_in_the_writer_thread_is_raised_not_lost(tmp_path):
    from homovis.recording import messages
    from homovis.recording.mcap_recording import Recording

    record = Recording(tmp_path / "bad.mcap", {}, np.eye(3), (64, 48), None)
    record._write("/cmd_vel", 0.0, messages.text("not a twist"))  # fails in the writer thread
    with pytest.raises(Exception, match="Twist|linear|attribute"):
        record.close()


def test_the_topics_written_once_are_offered_transient_local(rendered):
    path, _ = rendered
    with AnyReader([path]) as reader:
        durability = {
            c.topic: c.ext.offered_qos_profiles[0].durability.name for c in reader.connections
        }
    once = {topic: durability.pop(topic) for topic in ONCE}
    assert set(once.values()) == {"TRANSIENT_LOCAL"}  # late subscribers of ros2 bag play
    assert set(durability.values()) == {"VOLATILE"}
