"""Standard ROS 2 messages (Humble definitions, through ``rosbags``' type store) of a run.

Each builder returns a message object of the type store (``topics.TYPES`` lists every
topic a recording writes and its message type).  Stamps are the run's own time from 0 s (a recording
depends only on the run, not on the wall clock).
"""

from __future__ import annotations

import numpy as np

from homovis.core.validation import InputError

try:
    from rosbags.typesys import Stores, get_typestore
except ImportError:  # pragma: no cover - the message is the point
    raise InputError("recording needs rosbags and mcap: pip install 'homovis[ros]'") from None


STORE = get_typestore(Stores.ROS2_HUMBLE)
_T = STORE.types


def nanoseconds(t_s: float) -> int:
    """A run time as integer nanoseconds (MCAP's log time).

    Parameters
    ----------
    t_s : float
        [s], >= 0.

    Returns
    -------
    int
    """
    return int(round(t_s * 1e9))


def header(t_s: float, frame_id: str):
    """A ``std_msgs/Header``.

    Parameters
    ----------
    t_s : float
        The run time [s].
    frame_id : str

    Returns
    -------
    std_msgs/msg/Header
    """
    sec, nanosec = divmod(nanoseconds(t_s), 10**9)
    return _T["std_msgs/msg/Header"](
        stamp=_T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id
    )


def image(t_s: float, pixels: np.ndarray, frame_id: str):
    """A ``sensor_msgs/Image``.

    Parameters
    ----------
    t_s : float
        [s].
    pixels : numpy.ndarray
        (H, W) uint8 (``mono8``) or (H, W, 3) RGB (``rgb8``).
    frame_id : str

    Returns
    -------
    sensor_msgs/msg/Image
    """
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    channels = 1 if pixels.ndim == 2 else pixels.shape[2]
    if channels not in (1, 3):
        raise InputError(f"a recorded image must be grey or RGB, got shape {pixels.shape}")
    return _T["sensor_msgs/msg/Image"](
        header=header(t_s, frame_id),
        height=pixels.shape[0],
        width=pixels.shape[1],
        encoding="mono8" if channels == 1 else "rgb8",
        is_bigendian=0,
        step=pixels.shape[1] * channels,
        data=pixels.reshape(-1),
    )


def square_pixel_K(  # noqa: N802
    alpha_x: float, size: tuple[int, int], principal_point: tuple[float, float] | None = None
) -> np.ndarray:
    """K of a camera with square pixels, OpenCV's convention (the principal point from the
    top-left pixel's centre).

    Parameters
    ----------
    alpha_x : float
        Focal length [px].
    size : tuple of int
        (width, height) [px].
    principal_point : tuple of float, optional
        (column, row) [px]; default the image centre.

    Returns
    -------
    numpy.ndarray
        (3, 3) [px].
    """
    column, row = principal_point or ((size[0] - 1) / 2, (size[1] - 1) / 2)
    return np.array([[alpha_x, 0.0, column], [0.0, alpha_x, row], [0.0, 0.0, 1.0]])


def camera_info(t_s: float, frame_id: str, size: tuple[int, int], K: np.ndarray, d: tuple):  # noqa: N803
    """A ``sensor_msgs/CameraInfo``: no rectification, P = [K | 0].

    Parameters
    ----------
    t_s : float
        [s].
    frame_id : str
    size : tuple of int
        (width, height) [px].
    K : numpy.ndarray
        (3, 3) [px], OpenCV's convention (principal point from the top-left pixel).
    d : tuple of float
        OpenCV's distortion coefficients: 4-5 (``plumb_bob``) or 8 (``rational_polynomial``);
        none: five zeros.

    Returns
    -------
    sensor_msgs/msg/CameraInfo
    """
    coefficients = np.zeros(5) if len(d) == 0 else np.asarray(d, float)
    model = "rational_polynomial" if len(coefficients) == 8 else "plumb_bob"
    return _T["sensor_msgs/msg/CameraInfo"](
        header=header(t_s, frame_id),
        height=size[1],
        width=size[0],
        distortion_model=model,
        d=coefficients,
        k=np.asarray(K, float).reshape(9),
        r=np.eye(3).reshape(9),
        p=np.hstack([np.asarray(K, float), np.zeros((3, 1))]).reshape(12),
        binning_x=0,
        binning_y=0,
        roi=_T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        ),
    )


def _vector(x: float, y: float, z: float):
    return _T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def twist(v: float, omega: float):
    """A ``geometry_msgs/Twist`` (REP 103: ``linear.x`` forward, ``angular.z`` anticlockwise).

    Parameters
    ----------
    v : float
        Forward speed [m/s].
    omega : float
        Yaw rate [rad/s].

    Returns
    -------
    geometry_msgs/msg/Twist
    """
    return _T["geometry_msgs/msg/Twist"](linear=_vector(v, 0, 0), angular=_vector(0, 0, omega))


def _quaternion(rotation: tuple):
    x, y, z, w = rotation
    return _T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def odometry(t_s: float, frames: tuple[str, str], planar: np.ndarray, rotation: tuple, command):
    """A ``nav_msgs/Odometry`` of the true pose; covariances zero (it is the truth).

    Parameters
    ----------
    t_s : float
        [s].
    frames : tuple of str
        (parent, child) frame ids.
    planar : numpy.ndarray
        (3,) X [m], Y [m], yaw [rad] of the child in the parent.
    rotation : tuple of float
        The yaw as a quaternion (x, y, z, w).
    command : tuple of float
        (v [m/s], omega [rad/s]): the twist, in the child frame.

    Returns
    -------
    nav_msgs/msg/Odometry
    """
    pose = _T["geometry_msgs/msg/Pose"](
        position=_T["geometry_msgs/msg/Point"](x=float(planar[0]), y=float(planar[1]), z=0.0),
        orientation=_quaternion(rotation),
    )
    return _T["nav_msgs/msg/Odometry"](
        header=header(t_s, frames[0]),
        child_frame_id=frames[1],
        pose=_T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=_T["geometry_msgs/msg/TwistWithCovariance"](
            twist=twist(*command), covariance=np.zeros(36)
        ),
    )


def transforms(t_s: float, entries: list[tuple[str, str, tuple, tuple]]):
    """A ``tf2_msgs/TFMessage``.

    Parameters
    ----------
    t_s : float
        [s].
    entries : list of tuple
        (parent, child, translation (x, y, z) [m], rotation (x, y, z, w)) each.

    Returns
    -------
    tf2_msgs/msg/TFMessage
    """
    stamped = [
        _T["geometry_msgs/msg/TransformStamped"](
            header=header(t_s, parent),
            child_frame_id=child,
            transform=_T["geometry_msgs/msg/Transform"](
                translation=_vector(*translation), rotation=_quaternion(rotation)
            ),
        )
        for parent, child, translation, rotation in entries
    ]
    return _T["tf2_msgs/msg/TFMessage"](transforms=stamped)


def float_array(values: np.ndarray, labels: tuple[str, ...]):
    """A ``std_msgs/Float64MultiArray``, row-major.

    Parameters
    ----------
    values : numpy.ndarray
        Any shape.
    labels : tuple of str
        One per dimension of ``values`` (its layout's labels).

    Returns
    -------
    std_msgs/msg/Float64MultiArray
    """
    values = np.asarray(values, float)
    sizes = values.shape if values.ndim else (1,)
    strides = [int(np.prod(sizes[i:])) for i in range(len(sizes))]
    dims = [
        _T["std_msgs/msg/MultiArrayDimension"](label=label, size=size, stride=stride)
        for label, size, stride in zip(labels, sizes, strides, strict=True)
    ]
    return _T["std_msgs/msg/Float64MultiArray"](
        layout=_T["std_msgs/msg/MultiArrayLayout"](dim=dims, data_offset=0),
        data=values.reshape(-1),
    )


def text(value: str):
    """A ``std_msgs/String``.

    Parameters
    ----------
    value : str

    Returns
    -------
    std_msgs/msg/String
    """
    return _T["std_msgs/msg/String"](data=value)
