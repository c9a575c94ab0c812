"""Image sequences from disk or a camera: a folder of images, a video file, a device.

``open_frames(source, fps)`` checks the source before any work (it exists, it holds images
OpenCV can read, its first frame decodes) and returns a ``FrameSource`` whose ``frames()``
yields ``(stamp_s, image)`` in order:

- a **folder**: its image files sorted by name (``IMAGE_SUFFIXES``), stamps ``i / fps``;
- a **video file**: every frame OpenCV decodes, stamps from the container when it has
  them, else ``i / fps``;
- a **device index** (``0``, ``1``, ...): a live camera through ``cv2.VideoCapture``, stamps
  from the wall clock since the first frame;
- a **ROS 2 bag** (a folder with ``metadata.yaml``, SQLite or MCAP storage) or a bare
  **MCAP file** (``.mcap``, e.g. a homovis recording): the ``sensor_msgs/Image``
  (``mono8``, ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``) or ``sensor_msgs/CompressedImage``
  messages of one topic (``topic``; by default the only image topic outside ``/homovis/``,
  where a recording keeps its target image), stamps from their headers; read with the
  pure-Python ``rosbags`` library (``pip install 'homovis[ros]'``), no ROS installation.
  ``bag_lens`` reads the camera of the image topic's ``camera_info`` beside it.

Images come as RGB (or grey) uint8, as ``homovis measure`` reads them.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from homovis.core.validation import InputError, require_in_range
from homovis.images.calibration import Lens, lens_of

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
OWN_NAMESPACE = "/homovis/"  # a recording's own topics (its target image), never a camera's
ENCODINGS = {"mono8": 1, "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4}
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")
FPS_BOUND = (0.1, 1000.0)


def as_rgb(image: np.ndarray) -> np.ndarray:
    """An image as OpenCV decodes it (BGR, BGRA or grey) as RGB or grey.

    Parameters
    ----------
    image : numpy.ndarray
        (H, W), (H, W, 3) or (H, W, 4) uint8.

    Returns
    -------
    numpy.ndarray
        (H, W) or (H, W, 3).
    """
    if image.ndim == 3:
        code = cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        return cv2.cvtColor(image, code)
    return image


@dataclass(frozen=True)
class FrameSource:
    """A checked image sequence (module docstring).

    Parameters
    ----------
    kind : str
        ``folder``, ``video``, ``device`` or ``bag``.
    location : str
        The folder, the video file or the device index.
    fps : float
        Frames per second for stamps the source does not give [1/s].
    size : tuple of int
        (width, height) of the first frame [px].
    count : int or None
        Frames in a folder or (as the container says) a video; None for a device.
    files : tuple of pathlib.Path
        A folder's images, in order.
    topic : str
        A bag's image topic.
    """

    kind: str
    location: str
    fps: float
    size: tuple[int, int]
    count: int | None
    files: tuple[Path, ...] = ()
    topic: str = ""

    def frames(self) -> Iterator[tuple[float, np.ndarray]]:
        """The frames in order.

        Yields
        ------
        stamp_s : float
            Time of the frame [s] from the first.
        image : numpy.ndarray
            RGB or grey uint8.

        Raises
        ------
        InputError
            For a folder image that cannot be read or has another size.
        """
        if self.kind == "folder":
            for index, path in enumerate(self.files):
                yield index / self.fps, self._checked(read_image(path), str(path))
            return
        if self.kind == "bag":
            for index, (stamp, image) in enumerate(_bag_images(self.location, self.topic)):
                yield stamp, self._checked(image, f"message {index} on {self.topic}")
            return
        capture = _capture(self.location, self.kind)
        began = time.perf_counter()
        try:
            index = 0
            while True:
                ok, image = capture.read()
                if not ok:
                    return
                stamp = self._stamp(capture, index, began)
                yield stamp, self._checked(as_rgb(image), f"frame {index}")
                index += 1
        finally:
            capture.release()

    def _stamp(self, capture, index: int, began: float) -> float:
        if self.kind == "device":
            return time.perf_counter() - began
        milliseconds = capture.get(cv2.CAP_PROP_POS_MSEC)
        return milliseconds / 1e3 if milliseconds > 0 or index == 0 else index / self.fps

    def _checked(self, image: np.ndarray, where: str) -> np.ndarray:
        if (image.shape[1], image.shape[0]) != self.size:
            raise InputError(
                f"{where} is {image.shape[1]} x {image.shape[0]} px, the sequence "
                f"{self.size[0]} x {self.size[1]} px"
            )
        return image


def read_image(path: Path) -> np.ndarray:
    """An image file as RGB (or grey) uint8.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    numpy.ndarray
        (H, W, 3) or (H, W).

    Raises
    ------
    InputError
        If the file is missing or not an image.
    """
    if not path.is_file():
        raise InputError(f"no such image file: {path}")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"not an image OpenCV can read: {path}")
    return as_rgb(image)


def _capture(location: str, kind: str):
    capture = cv2.VideoCapture(int(location) if kind == "device" else location)
    if not capture.isOpened():
        what = "camera device" if kind == "device" else "video OpenCV can read"
        raise InputError(f"not a {what}: {location}")
    return capture


def open_frames(
    source: str | Path, fps: float | None = None, topic: str | None = None
) -> FrameSource:
    """Check an image sequence and say what it is (module docstring).

    Parameters
    ----------
    source : str or pathlib.Path
        A folder, a video file or a device index.
    fps : float, optional
        Frames per second [1/s], in ``FPS_BOUND``: the stamps of a folder (default 10) and of
        a video without its own.
    topic : str, optional
        A bag's image topic (default: its only one).

    Returns
    -------
    FrameSource

    Raises
    ------
    InputError
        If the source is missing, empty, unreadable, or ``fps`` is out of range.
    """
    given = 10.0 if fps is None else require_in_range("fps", fps, *FPS_BOUND)
    text = str(source)
    if topic is not None and not is_bag(text):
        raise InputError(
            f"--topic is for ROS 2 bags and MCAP files; {text} is neither (no metadata.yaml)"
        )
    if text.isdigit():
        return _opened(text, "device", given, None)
    path = Path(text)
    if is_bag(path):
        return _opened_bag(path, topic, given)
    if path.is_dir():
        files = tuple(sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES))
        if not files:
            raise InputError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder {path}")
        first = read_image(files[0])
        return FrameSource(
            "folder", text, given, (first.shape[1], first.shape[0]), len(files), files
        )
    if not path.is_file():
        raise InputError(f"no such folder, video file or device: {text}")
    return _opened(text, "video", given, None)


def _opened(location: str, kind: str, fps: float, count: int | None) -> FrameSource:
    """A video or device source after its first frame decoded."""
    capture = _capture(location, kind)
    try:
        ok, image = capture.read()
        if not ok:
            raise InputError(f"no frame could be decoded from {location}")
        frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) if kind == "video" else 0
        own_fps = capture.get(cv2.CAP_PROP_FPS) if kind == "video" else 0.0
    finally:
        capture.release()
    rate = own_fps if FPS_BOUND[0] <= own_fps <= FPS_BOUND[1] else fps
    return FrameSource(
        kind, location, rate, (image.shape[1], image.shape[0]), frames if frames > 0 else count
    )


def is_bag(path: str | Path) -> bool:
    """Whether a path is a ROS 2 bag (a folder with ``metadata.yaml``) or an MCAP file.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    bool
    """
    path = Path(path)
    return (path / "metadata.yaml").is_file() or (path.suffix == ".mcap" and path.is_file())


@contextmanager
def _reading(path: Path) -> Iterator:
    """A bag or MCAP file opened with ``rosbags``' ``AnyReader``; a file it cannot read is an
    input error."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise InputError("reading ROS 2 bags needs rosbags: pip install 'homovis[ros]'") from None
    try:
        reader = AnyReader([path])
        reader.open()
    except Exception as error:  # rosbags raises its own errors for broken bags
        first_line = (str(error).splitlines() or [type(error).__name__])[0]
        raise InputError(f"not a ROS 2 bag rosbags can read: {path} ({first_line})") from None
    try:
        yield reader
    finally:
        reader.close()


def _opened_bag(path: Path, topic: str | None, fps: float) -> FrameSource:
    """A ROS 2 bag's image topic, checked: it exists, and its first message decodes."""
    with _reading(path) as reader:
        images = sorted(c.topic for c in reader.connections if c.msgtype in IMAGE_TYPES)
        count = {c.topic: c.msgcount for c in reader.connections}
    cameras = [name for name in images if not name.startswith(OWN_NAMESPACE)]
    if topic is None:
        if len(cameras) != 1:
            raise InputError(f"{path}: choose the image topic with --topic, one of {images}")
        topic = cameras[0]
    elif topic not in images:
        raise InputError(f"{path}: no image topic {topic!r}; its image topics are {images}")
    first = next(iter(_bag_images(str(path), topic)), None)
    if first is None:
        raise InputError(f"{path}: no message on {topic}")
    size = (first[1].shape[1], first[1].shape[0])
    return FrameSource("bag", str(path), fps, size, count[topic], topic=topic)


def bag_lens(source: FrameSource) -> Lens | None:
    """The camera of a bag's image topic, from the first ``sensor_msgs/CameraInfo`` on the
    ``camera_info`` topic beside it (``/camera/image_raw`` -> ``/camera/camera_info``).

    Parameters
    ----------
    source : FrameSource
        An opened sequence (not a bag: None).

    Returns
    -------
    Lens or None
        None when the source is not a bag or has no such topic.

    Raises
    ------
    InputError
        For a camera_info that is not a pinhole camera's (``lens_of``).
    """
    if source.kind != "bag":
        return None
    topic = source.topic.rsplit("/", 1)[0] + "/camera_info"
    for msgtype, info in topic_messages(source.location, topic):
        if msgtype != "sensor_msgs/msg/CameraInfo":
            return None
        K = np.asarray(info.k, float).reshape(3, 3)  # noqa: N806
        size = [info.width, info.height]
        where = f"{source.location} {topic}"
        return lens_of(K, tuple(np.asarray(info.d, float)), size, where)
    return None


def topic_messages(location: str | Path, topic: str) -> Iterator[tuple[str, Any]]:
    """Every message on one topic of a bag or MCAP file, in order, deserialized.

    Parameters
    ----------
    location : str or pathlib.Path
    topic : str

    Returns
    -------
    Iterator of (str, object)
        See Yields.

    Yields
    ------
    msgtype : str
        The message type (``sensor_msgs/msg/Image``, ...).
    message : object
        The message (``rosbags``' type store).
    """
    with _reading(Path(location)) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:  # (rosbags reads every topic for an empty list)
            return
        for connection, _, raw in reader.messages(connections=connections):
            yield connection.msgtype, reader.deserialize(raw, connection.msgtype)


def _bag_images(location: str, topic: str) -> Iterator[tuple[float, np.ndarray]]:
    """(stamp [s] from the first header, image) of every message on the topic, in order."""
    first = None
    for msgtype, message in topic_messages(location, topic):
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        first = stamp if first is None else first
        yield stamp - first, decoded_image(message, msgtype)


def decoded_image(message, msgtype: str) -> np.ndarray:
    """An Image or CompressedImage message as RGB or grey uint8.

    Parameters
    ----------
    message : object
        A deserialized ``sensor_msgs/Image`` or ``CompressedImage``.
    msgtype : str
        Its type.

    Returns
    -------
    numpy.ndarray
        (H, W) or (H, W, 3) uint8.

    Raises
    ------
    InputError
        For an encoding that is not read, or a compressed image OpenCV cannot decode.
    """
    if msgtype.endswith("CompressedImage"):
        image = cv2.imdecode(np.frombuffer(bytes(message.data), np.uint8), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise InputError(f"a CompressedImage ({message.format}) that OpenCV cannot decode")
        return as_rgb(image)
    channels = ENCODINGS.get(message.encoding)
    if channels is None:
        raise InputError(
            f"image encoding {message.encoding!r} is not read; use one of {sorted(ENCODINGS)}"
        )
    rows = np.frombuffer(bytes(message.data), np.uint8).reshape(message.height, message.step)
    pixels = rows[:, : message.width * channels].reshape(message.height, message.width, -1)
    if channels == 1:
        return pixels[..., 0].copy()
    if message.encoding.startswith("bgr"):
        return as_rgb(pixels.copy())
    return np.ascontiguousarray(pixels[..., :3])
