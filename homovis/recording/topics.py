"""The topics of a recording and their ROS 2 message types (no ROS library needed), and what a
frame writes to the ``/homovis`` ones (``frame_measurement``)."""

from __future__ import annotations

import numpy as np

from homovis.generated.statuses import Status
from homovis.sim.frame_outputs import Outputs

IMAGE_TOPIC = "/camera/image_raw"
CAMERA_INFO_TOPIC = "/camera/camera_info"
TARGET_IMAGE_TOPIC = "/homovis/target_image"
RUN_TOPIC = "/homovis/run"
# topic -> message type, in the order a recording registers them
TYPES = {
    RUN_TOPIC: "std_msgs/msg/String",
    TARGET_IMAGE_TOPIC: "sensor_msgs/msg/Image",
    IMAGE_TOPIC: "sensor_msgs/msg/Image",
    CAMERA_INFO_TOPIC: "sensor_msgs/msg/CameraInfo",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/homovis/homography": "std_msgs/msg/Float64MultiArray",
    "/homovis/measurement": "std_msgs/msg/Float64MultiArray",
    "/homovis/status": "std_msgs/msg/String",
}
# the entries of /homovis/measurement, as its layout labels them
MEASUREMENT_FIELDS = ("h13_px", "h33", "phi_rad", "phi_t_rad", "h13_d_px", "h33_d")
# The QoS a recording says each topic was offered with, as rosbag2 (Humble) writes it in the
# channel's ``offered_qos_profiles``: reliable and volatile, except the topics written once,
# which are transient-local so that ``ros2 bag play``'s late subscribers still get them (as
# /tf_static is in ROS).  history 3 = unknown, reliability 1 = reliable, durability 1 =
# transient local / 2 = volatile, liveliness 1 = automatic; infinite durations.
LATCHED = ("/tf_static", RUN_TOPIC, TARGET_IMAGE_TOPIC)
_INFINITE = "{sec: 2147483647, nsec: 4294967295}"


def _qos(durability: int) -> str:
    return (
        f"- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n"
        f"  deadline: {_INFINITE}\n  lifespan: {_INFINITE}\n  liveliness: 1\n"
        f"  liveliness_lease_duration: {_INFINITE}\n  avoid_ros_namespace_conventions: false\n"
    )


LATCHED_QOS, DEFAULT_QOS = _qos(1), _qos(2)


def frame_measurement(outputs: Outputs, desired: tuple, status: np.ndarray) -> dict:
    """Run 0's ``/homovis`` payload of a frame, as ``Recording.frame`` takes it.

    Parameters
    ----------
    outputs : Outputs
        The measurements the frame's command was computed from.
    desired : tuple of numpy.ndarray
        (h13_d, h33_d), each (R,).
    status : numpy.ndarray of int
        (R,) the applied ``Status`` codes.

    Returns
    -------
    dict
        ``H`` (3, 3), ``values`` (``MEASUREMENT_FIELDS``, in order) and ``status`` (its name).
    """
    values = (outputs.h13, outputs.h33, outputs.phi, outputs.phi_t, *desired)
    return {
        "H": outputs.H[0],
        "values": np.array([float(value[0]) for value in values]),
        "status": Status(int(status[0])).name.lower(),
    }
