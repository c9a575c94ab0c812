"""Image sequences from disk or a camera: a folder of images, a video file, a device.

``open_frames(source, fps)`` checks the source before any work (it exists, it holds images
OpenCV can read, its first frame decodes) and returns a ``FrameSource`` whose ``frames()``
yields ``(stamp_s, image)`` in order:

- a **folder**: its image files sorted by name (``IMAGE_SUFFIXES``), stamps ``i / fps``;
- a **video file**: every frame OpenCV decodes, stamps from the container when it has
  them, else ``i / fps``;
- a **device index** (``0``, ``1``, ...): a live camera through ``cv2.VideoCapture``, stamps
  from the wall clock since the first frame.

Images come as RGB (or grey) uint8, as ``homovis measure`` reads them.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from homovis.core.validation import InputError, require_in_range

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
        ``folder``, ``video`` or ``device``.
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
    """

    kind: str
    location: str
    fps: float
    size: tuple[int, int]
    count: int | None
    files: tuple[Path, ...] = ()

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
                yield index / self.fps, self._checked(_read(path), str(path))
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


def _read(path: Path) -> np.ndarray:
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


def open_frames(source: str | Path, fps: float | None = None) -> FrameSource:
    """Check an image sequence and say what it is (module docstring).

    Parameters
    ----------
    source : str or pathlib.Path
        A folder, a video file or a device index.
    fps : float, optional
        Frames per second [1/s], in ``FPS_BOUND``: the stamps of a folder (default 10) and of
        a video without its own.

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
    if text.isdigit():
        return _opened(text, "device", given, None)
    path = Path(text)
    if path.is_dir():
        files = tuple(sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES))
        if not files:
            raise InputError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder {path}")
        first = _read(files[0])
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
