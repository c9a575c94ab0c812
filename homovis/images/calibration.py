"""Cameras from calibration files, and the lens: OpenCV's and ROS's formats, distortion.

Two formats are read:

- **OpenCV** (YAML with a ``%YAML:1.0`` header, or XML), as ``cv2.FileStorage`` and OpenCV's
  calibration samples write it: ``camera_matrix`` (3 x 3), ``distortion_coefficients``
  (1 x n or n x 1), ``image_width``, ``image_height``.
- **ROS** ``camera_info`` YAML, as the ROS camera calibrator writes it: ``image_width``,
  ``image_height``, ``camera_matrix: {rows, cols, data}``, ``distortion_model``
  (``plumb_bob`` or ``rational_polynomial``), ``distortion_coefficients: {data}``.

OpenCV's distortion model is used for both: (k1, k2, p1, p2[, k3[, k4, k5, k6]]) with 4, 5 or 8
coefficients (plumb-bob is the first five, ROS's rational polynomial the eight).

The front end works on ideal images: ``Lens.rectify`` resamples an image, in one
``cv2.remap`` with maps computed once, to a pinhole camera without distortion and with square
pixels, ``alpha_x = f_x`` and the calibrated principal point (f_y != f_x scales the rows by
f_x / f_y).  Everything downstream (features, alignment, tracking) then sees the camera of
eq. (1) with ``alpha_x = alpha_y``.  ``Lens.distort_map`` goes the other way, for the
renderer, which draws what the lens sees through it (one resampling from the textures, as
without a lens).  Non-zero skew is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np

from homovis.core.validation import InputError, require_choice
from homovis.images.rendering import PixelMap
from homovis.model.camera import ALPHA_X_BOUND_PX, Camera

DISTORTION_COUNTS = (0, 4, 5, 8)  # coefficient counts of the models read (module docstring)
DISTORTION_MODELS = {"plumb_bob": (0, 4, 5), "rational_polynomial": (8,), "none": (0,)}
DISTORTION_BOUND = 1e3  # |coefficient|: larger is not a lens but a broken file
MAX_FILE_BYTES = 1_000_000


@dataclass(frozen=True)
class Lens:
    """A calibrated camera: intrinsics in pixels, OpenCV distortion, the image size.

    Parameters
    ----------
    fx, fy : float
        Focal lengths along the columns and the rows [px].
    cx, cy : float
        Principal point: column and row from the top-left pixel's centre [px].
    distortion : tuple of float
        OpenCV's (k1, k2, p1, p2[, k3[, k4, k5, k6]]), or empty for none.
    width, height : int
        Image size [px].
    source : str
        Where it was read from (for the records).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...]
    width: int
    height: int
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.distortion, (list, tuple)):
            raise InputError(
                f"{self._where}distortion must be a list of coefficients, got {self.distortion!r}"
            )
        object.__setattr__(self, "distortion", tuple(self.distortion))  # a list read as given
        low, high = ALPHA_X_BOUND_PX
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not (np.isfinite(value) and low <= value <= high):
                raise InputError(
                    f"{self._where}{name} must be in [{low:g}, {high:g}] px, got {value}"
                )
        for name, size in (("width", self.width), ("height", self.height)):
            if not 8 <= size <= 20_000:
                raise InputError(f"{self._where}image_{name} must be in [8, 20000] px, got {size}")
        for name, value, size in (("cx", self.cx, self.width), ("cy", self.cy, self.height)):
            if not (np.isfinite(value) and 0.0 <= value <= size - 1):
                raise InputError(
                    f"{self._where}{name} must lie in the image, [0, {size - 1}] px, got {value}"
                )
        if len(self.distortion) not in DISTORTION_COUNTS:
            raise InputError(
                f"{self._where}distortion must have {DISTORTION_COUNTS[1:]} coefficients (or "
                f"none), got {len(self.distortion)}"
            )
        if not all(np.isfinite(k) and abs(k) <= DISTORTION_BOUND for k in self.distortion):
            raise InputError(
                f"{self._where}distortion coefficients must be finite and within "
                f"±{DISTORTION_BOUND:g}, got {list(self.distortion)}"
            )

    @property
    def _where(self) -> str:
        return f"{self.source}: " if self.source else ""

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the calibration matrix is K everywhere
        """The calibrated K [px], OpenCV's convention (principal point from the top-left).

        Returns
        -------
        numpy.ndarray
            (3, 3).
        """
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def ideal_K(self) -> np.ndarray:  # noqa: N802
        """K of the rectified images: square pixels, ``alpha_x = f_x``, no distortion [px].

        Returns
        -------
        numpy.ndarray
            (3, 3).
        """
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fx, self.cy], [0.0, 0.0, 1.0]])

    @property
    def principal_point(self) -> tuple[float, float]:
        """(column, row) of the principal point from the top-left pixel's centre [px].

        Returns
        -------
        tuple of float
        """
        return self.cx, self.cy

    def ideal_camera(self) -> Camera:
        """The camera of ``ideal_K``: whose images ``rectify`` gives and through which the
        renderer draws what the lens sees (``distort_map``).

        Returns
        -------
        Camera
            alpha_x = alpha_y = f_x, the principal point as an offset from the image centre
            [px].
        """
        x0, y0 = self.cx - (self.width - 1) / 2, self.cy - (self.height - 1) / 2
        return Camera(self.fx, self.fx, x0, y0, 0.0, self.width, self.height)

    def rectified_camera(self) -> Camera:
        """The camera of eq. (1) that the rectified images, measured in pixels centred on the
        principal point, belong to.

        Returns
        -------
        Camera
            alpha_x = alpha_y = f_x [px], no offset, the image size.
        """
        return Camera(self.fx, self.fx, 0.0, 0.0, 0.0, self.width, self.height)

    @property
    def is_ideal(self) -> bool:
        """True when rectifying changes nothing (no distortion, square pixels).

        Returns
        -------
        bool
        """
        return self.fx == self.fy and not any(self.distortion)

    @property
    def model(self) -> str:
        """The distortion model's ROS name.

        Returns
        -------
        str
            ``none``, ``plumb_bob`` or ``rational_polynomial``.
        """
        if not any(self.distortion):
            return "none"
        return "rational_polynomial" if len(self.distortion) == 8 else "plumb_bob"

    @cached_property
    def _rectify_maps(self) -> tuple[np.ndarray, np.ndarray]:
        return cv2.initUndistortRectifyMap(
            self.K,
            np.asarray(self.distortion, float),
            None,
            self.ideal_K,
            (self.width, self.height),
            cv2.CV_32FC1,
        )

    @cached_property
    def distort_map(self) -> PixelMap:
        """Where each pixel of the lens's image looks in the ideal camera's image
        (``ideal_camera``): ``cv2.undistortPoints`` of every pixel, re-projected by
        ``ideal_K``; built once per lens, for ``render(pixel_map=...)``.

        Returns
        -------
        PixelMap
            (columns, rows) [px], (height, width) each, array coordinates.
        """
        rows, columns = np.mgrid[0 : self.height, 0 : self.width].astype(np.float32)
        pixels = np.stack([columns.ravel(), rows.ravel()], -1)[:, None, :]
        ideal = cv2.undistortPoints(
            pixels, self.K, np.asarray(self.distortion, float), P=self.ideal_K
        ).reshape(self.height, self.width, 2)
        return PixelMap(ideal[..., 0], ideal[..., 1])

    def _checked_image(self, image: np.ndarray) -> np.ndarray:
        image = np.asarray(image)
        if image.shape[:2] != (self.height, self.width):
            calibrated = self.source or "the calibration"
            raise InputError(
                f"the image is {image.shape[1]} x {image.shape[0]} px but {calibrated} is for "
                f"{self.width} x {self.height} px"
            )
        return image

    def rectify(self, image: np.ndarray) -> np.ndarray:
        """The image the ideal camera (``ideal_K``, no distortion) would have taken.

        Parameters
        ----------
        image : numpy.ndarray
            (height, width) or (height, width, channels), as taken through the lens.

        Returns
        -------
        numpy.ndarray
            The same shape and dtype; bicubic resampling (the image itself when
            ``is_ideal``): along the rendered lens sequence of ``homovis.experiments.lens``
            it kept h33 within 1.26 times the undistorted error, against 1.55 times bilinear
            (one run each, 2026-12-18), for 3 times a bilinear remap's cost.
        """
        image = self._checked_image(image)
        if self.is_ideal:
            return image
        columns, rows = self._rectify_maps
        return np.asarray(
            cv2.remap(image, columns, rows, cv2.INTER_CUBIC, borderMode=cv2.BORDER_CONSTANT)
        )

    def record(self) -> dict:
        """What a record says of the camera it used.

        Returns
        -------
        dict
            ``source``, ``fx_px``, ``fy_px``, ``principal_point_px`` (column, row),
            ``distortion_model``, ``distortion``, ``image_size_px`` (width, height).
        """
        return {
            "source": self.source,
            "fx_px": self.fx,
            "fy_px": self.fy,
            "principal_point_px": list(self.principal_point),
            "distortion_model": self.model,
            "distortion": list(self.distortion),
            "image_size_px": [self.width, self.height],
        }


def load_lens(path: Path | str) -> Lens:
    """A calibration file (module docstring: OpenCV YAML or XML, or ROS ``camera_info``).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    Lens

    Raises
    ------
    InputError
        If the file is missing, unreadable, in neither format, or its values are out of range
        (the message names the file and the field).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"no such calibration file: {path}")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise InputError(f"{path}: a calibration file is a few kB, this one is larger than 1 MB")
    text = path.read_bytes()[:64].lstrip()
    if text.startswith((b"%YAML", b"<?xml", b"<opencv_storage")):
        return _from_opencv(path)
    return _from_ros(path)


def _from_opencv(path: Path) -> Lens:
    """An OpenCV calibration file, read with ``cv2.FileStorage``."""
    try:
        storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as error:
        raise InputError(f"{path}: not a file OpenCV can read ({error.err})") from None
    try:
        K = _opencv_matrix(storage, "camera_matrix", path)
        node = storage.getNode("distortion_coefficients")
        distortion = () if node.empty() else tuple(_as_array(node.mat(), path).ravel())
        size = [_opencv_int(storage, f"image_{name}", path) for name in ("width", "height")]
    finally:
        storage.release()
    return lens_of(K, distortion, size, str(path))


def _opencv_matrix(storage, name: str, path: Path) -> np.ndarray:
    node = storage.getNode(name)
    if node.empty():
        raise InputError(f"{path}: no {name}")
    return _as_array(node.mat(), path, name)


def _opencv_int(storage, name: str, path: Path) -> int:
    node = storage.getNode(name)
    if node.empty() or not (node.isReal() or node.isInt()):
        raise InputError(f"{path}: no {name} (a number of pixels)")
    return int(node.real())


def _as_array(value, path: Path, name: str = "distortion_coefficients") -> np.ndarray:
    if value is None:
        raise InputError(f"{path}: {name} is not a matrix")
    return np.asarray(value, float)


def _from_ros(path: Path) -> Lens:
    """A ROS ``camera_info`` YAML file."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: not YAML ({str(error).splitlines()[0]})") from None
    if not isinstance(data, dict) or "camera_matrix" not in data:
        raise InputError(
            f"{path}: neither an OpenCV calibration file (%YAML:1.0 or XML) nor a ROS "
            "camera_info file (no camera_matrix)"
        )
    K = _ros_matrix(data, "camera_matrix", path)
    model = data.get("distortion_model", "plumb_bob")
    require_choice(f"{path}: distortion_model", model, sorted(DISTORTION_MODELS))
    distortion = tuple(_ros_matrix(data, "distortion_coefficients", path).ravel())
    if len(distortion) not in DISTORTION_MODELS[model]:
        raise InputError(
            f"{path}: {model} takes {DISTORTION_MODELS[model]} coefficients, got {len(distortion)}"
        )
    size = []
    for name in ("image_width", "image_height"):
        if not isinstance(data.get(name), int):
            raise InputError(f"{path}: no {name} (a number of pixels)")
        size.append(data[name])
    return lens_of(K, distortion, size, str(path))


def _ros_matrix(data: dict, name: str, path: Path) -> np.ndarray:
    node = data.get(name)
    if not isinstance(node, dict) or not isinstance(node.get("data"), list):
        raise InputError(f"{path}: {name} must be a mapping with rows, cols and data")
    try:
        values = np.asarray(node["data"], float)
        return values.reshape(int(node.get("rows", 1)), int(node.get("cols", values.size)))
    except (TypeError, ValueError):
        raise InputError(f"{path}: {name} data must be rows x cols numbers") from None


def lens_of(K: np.ndarray, distortion: tuple, size: list[int], source: str) -> Lens:  # noqa: N803
    """The Lens of a calibration read from a file or a message, after the checks that K is
    a pinhole camera's.

    Parameters
    ----------
    K : numpy.ndarray
        (3, 3) [px], OpenCV's convention.
    distortion : tuple of float
        OpenCV's coefficients (all zero or empty: none).
    size : list of int
        (width, height) [px].
    source : str
        Where it came from, for the messages and the records.

    Returns
    -------
    Lens

    Raises
    ------
    InputError
        For skew, a K that is not a pinhole camera's, or a value out of range.
    """
    if K.shape != (3, 3):
        raise InputError(f"{source}: camera_matrix must be 3 x 3, got {K.shape[0]} x {K.shape[1]}")
    if not np.all(np.isfinite(K)) or not np.allclose(K[2], (0.0, 0.0, 1.0)) or K[1, 0] != 0.0:
        raise InputError(f"{source}: camera_matrix must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]")
    if K[0, 1] != 0.0:
        raise InputError(
            f"{source}: skew (camera_matrix[0][1] = {K[0, 1]:g}) is not supported; "
            "calibrate with zero skew (OpenCV's default)"
        )
    return Lens(
        float(K[0, 0]),
        float(K[1, 1]),
        float(K[0, 2]),
        float(K[1, 2]),
        tuple(float(k) for k in distortion),
        int(size[0]),
        int(size[1]),
        source,
    )
