"""A run written as one MCAP file of standard ROS 2 messages, frame by frame.

``Recording`` registers every topic of ``topics.TYPES`` with its ROS 2 message definition
(``ros2msg`` schemas, CDR encoding: what ``ros2 bag``, Foxglove, Rerun and ``rosbags`` read)
and writes zstd-compressed chunks (the lossless images are most of the file).  A writer thread
serializes and compresses (zstd releases the GIL), so the loop only hands messages over; the
queue between them is bounded (``QUEUED_MESSAGES``), and an error in the thread is raised by
the next call.  What is
written per frame (``frame``): the camera image and its ``CameraInfo`` when there is an image;
``/cmd_vel``; the true pose as ``/odom`` and ``/tf`` when it is known (simulation); the
measured H, the measured and desired values and the status.  Once, at t = 0: the run's
description (``/homovis/run``, JSON), the target image and the camera mount (``/tf_static``).
"""

from __future__ import annotations

import json
import queue
import threading
from pathlib import Path
from types import TracebackType

import numpy as np

from homovis.core.validation import InputError
from homovis.recording import messages, topics
from homovis.recording.ros_frames import (
    BASE_FRAME,
    CAMERA_FRAME,
    ODOM_FRAME,
    camera_mount,
    ros_planar_pose,
    yaw_quaternion,
)

try:
    from mcap.writer import CompressionType, Writer
except ImportError:  # pragma: no cover
    raise InputError("recording needs rosbags and mcap: pip install 'homovis[ros]'") from None


QUEUED_MESSAGES = 256  # at most this many messages wait for the writer thread (~25 frames)


class Recording:
    """An MCAP file being written (module docstring); a context manager.

    Parameters
    ----------
    path : pathlib.Path
        The ``.mcap`` file (overwritten).
    run : dict
        The run's description (strict JSON), written to ``/homovis/run``.
    K : numpy.ndarray
        (3, 3) the camera the front end was told [px], for ``CameraInfo``.
    size : tuple of int
        (width, height) of the images [px].
    camera_offset : tuple of float or None
        The camera's (forward l_z, lateral l_x) from the axle [m], for ``/tf_static``; None
        when the mount is unknown (a recorded sequence).
    distortion : tuple of float
        The camera's OpenCV distortion coefficients (none: ideal).
    """

    def __init__(
        self,
        path: Path,
        run: dict,
        K: np.ndarray,  # noqa: N803
        size: tuple[int, int],
        camera_offset: tuple[float, float] | None,
        distortion: tuple[float, ...] = (),
    ) -> None:
        self._file = Path(path).open("wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="homovis")
        self._channels = {topic: self._channel(topic, kind) for topic, kind in topics.TYPES.items()}
        self._camera = (K, size, distortion)
        self._queue: queue.Queue = queue.Queue(QUEUED_MESSAGES)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._drain, name="mcap writer", daemon=True)
        self._thread.start()
        self._write(topics.RUN_TOPIC, 0.0, messages.text(json.dumps(run, allow_nan=False)))
        if camera_offset is not None:
            mount = (BASE_FRAME, CAMERA_FRAME, *camera_mount(camera_offset))
            self._write("/tf_static", 0.0, messages.transforms(0.0, [mount]))

    def _channel(self, topic: str, kind: str) -> int:
        definition = messages.STORE.generate_msgdef(kind, ros_version=2)[0]
        schema = self._writer.register_schema(kind, "ros2msg", definition.encode())
        qos = topics.LATCHED_QOS if topic in topics.LATCHED else topics.DEFAULT_QOS
        return self._writer.register_channel(
            topic, "cdr", schema, metadata={"offered_qos_profiles": qos}
        )

    def _write(self, topic: str, t_s: float, message) -> None:
        """Hand one message to the writer thread (it blocks while the queue is full)."""
        if self._error is not None:
            raise self._error
        self._queue.put((topic, t_s, message))

    def _drain(self) -> None:
        """The writer thread: serialize and write until ``close`` sends None; after an error,
        keep taking (and dropping) messages so that the loop never blocks."""
        while (item := self._queue.get()) is not None:
            if self._error is not None:
                continue
            topic, t_s, message = item
            try:
                raw = messages.STORE.serialize_cdr(message, topics.TYPES[topic])
                stamp = messages.nanoseconds(t_s)
                self._writer.add_message(self._channels[topic], stamp, bytes(raw), stamp)
            except BaseException as error:  # raised again in the loop's thread
                self._error = error

    def target(self, pixels: np.ndarray) -> None:
        """The target image, at t = 0.

        Parameters
        ----------
        pixels : numpy.ndarray
            (H, W) or (H, W, 3) uint8.
        """
        self._write(topics.TARGET_IMAGE_TOPIC, 0.0, messages.image(0.0, pixels, CAMERA_FRAME))

    def frame(
        self,
        t_s: float,
        command: tuple[float, float],
        measured: dict | None,
        *,
        pixels: np.ndarray | None = None,
        pose: np.ndarray | None = None,
    ) -> None:
        """One frame.

        Parameters
        ----------
        t_s : float
            The frame's time [s].
        command : tuple of float
            (v [m/s], omega [rad/s]) held until the next frame.
        measured : dict or None
            ``H`` (3, 3), ``values`` (the ``topics.MEASUREMENT_FIELDS``) and ``status`` (a
            status name); None for a frame without a new measurement (nothing is written to
            the three ``/homovis`` topics).
        pixels : numpy.ndarray, optional
            The camera image.
        pose : numpy.ndarray, optional
            (3,) the true axle pose, x [m], z [m], phi [rad].
        """
        if pixels is not None:
            K, size, distortion = self._camera
            self._write(topics.IMAGE_TOPIC, t_s, messages.image(t_s, pixels, CAMERA_FRAME))
            info = messages.camera_info(t_s, CAMERA_FRAME, size, K, distortion)
            self._write(topics.CAMERA_INFO_TOPIC, t_s, info)
        self._write("/cmd_vel", t_s, messages.twist(*command))
        if pose is not None:
            planar = ros_planar_pose(pose)
            rotation = yaw_quaternion(planar[2])
            frames = (ODOM_FRAME, BASE_FRAME)
            odometry = messages.odometry(t_s, frames, planar, rotation, command)
            self._write("/odom", t_s, odometry)
            moved = (*frames, (planar[0], planar[1], 0.0), rotation)
            self._write("/tf", t_s, messages.transforms(t_s, [moved]))
        if measured is None:
            return
        H = messages.float_array(measured["H"], ("rows", "columns"))  # noqa: N806
        self._write("/homovis/homography", t_s, H)
        values = messages.float_array(measured["values"], (",".join(topics.MEASUREMENT_FIELDS),))
        self._write("/homovis/measurement", t_s, values)
        self._write("/homovis/status", t_s, messages.text(measured["status"]))

    def close(self) -> None:
        """Wait for the writer thread, write the summary and close the file.

        Raises
        ------
        Exception
            What the writer thread raised, if anything.
        """
        if self._file.closed:
            return
        self._queue.put(None)
        self._thread.join()
        try:
            if self._error is None:
                self._writer.finish()
        finally:
            self._file.close()
        if self._error is not None:
            raise self._error

    def __enter__(self) -> Recording:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
