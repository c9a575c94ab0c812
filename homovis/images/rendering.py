"""Rendered camera images of a textured world: the dominant plane and panels in front of it.

The world is a set of textured planar quadrilaterals in the target frame (metres): the
dominant plane (the scene's ``Plane``, n^T X + d = 0) covered by a mosaic of photographs,
and a few upright panels between it and the target, each with its own photograph, which
give the off-plane matches their parallax.  A camera at pose (x, z, phi) sees a quad
through the homography from texture pixels to image pixels,
``K R(phi) [e_u / W_t, e_v / H_t, P_0 - c]`` (eq. 1 applied to the quad's plane), so each
face is one ``cv2.warpPerspective``; faces are drawn far to near (no face of this world
crosses another; the plane first, as it is behind every panel), each masked by its
outline clipped to the half-space in front of the camera.  Optional Gaussian blur and
sensor noise follow.

Image coordinates: the camera's pixel (u, v), centred on the principal point, is column
u + (W - 1) / 2 and row v + (H - 1) / 2 of the array (pixel centres at integers, as
OpenCV's); ``homovis.images.pair`` uses the same convention by default.

The photographs are scikit-image's bundled samples (``skimage.data``, loaded offline).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import cv2
import numpy as np

from homovis.core.validation import InputError, require_finite, require_nonnegative
from homovis.model.camera import Camera
from homovis.model.scene import Plane

NEAR_M = 0.05  # faces are clipped to depths beyond this [m]
MAP_CELL_PX = 8  # a pixel map's cells, whose ranges say which output pixels may see a face


@dataclass(frozen=True)
class PixelMap:
    """Where each pixel of an image looks in a pinhole camera's image (``render``): built
    once, checked, with the ranges that let ``render`` draw only where a face can be seen.

    Parameters
    ----------
    columns, rows : numpy.ndarray
        (H, W) the point of the camera's image each pixel shows, array coordinates [px]
        (``homovis.images.calibration.Lens.distort_map``: a lens's image).
    """

    columns: np.ndarray
    rows: np.ndarray
    low: np.ndarray = field(init=False, repr=False)  # (2,) lowest (column, row) covered
    high: np.ndarray = field(init=False, repr=False)  # (2,) highest
    cells: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)  # per cell, both

    def __post_init__(self) -> None:
        try:
            columns, rows = (np.asarray(part, np.float32) for part in (self.columns, self.rows))
        except (TypeError, ValueError) as error:
            raise InputError(f"a pixel map's columns and rows must be arrays: {error}") from None
        if columns.ndim != 2 or columns.shape != rows.shape:
            raise InputError(
                f"a pixel map's columns and rows must be two (H, W) arrays of one shape, got "
                f"{columns.shape} and {rows.shape}"
            )
        if not (np.all(np.isfinite(columns)) and np.all(np.isfinite(rows))):
            raise InputError("a pixel map must be finite")
        points = np.stack([columns, rows], -1)
        pad = [(0, -size % MAP_CELL_PX) for size in columns.shape] + [(0, 0)]
        padded = np.pad(points, pad, mode="edge")
        high_cells, wide_cells = padded.shape[0] // MAP_CELL_PX, padded.shape[1] // MAP_CELL_PX
        blocks = padded.reshape(high_cells, MAP_CELL_PX, wide_cells, MAP_CELL_PX, 2)
        for name, value in (
            ("columns", columns),
            ("rows", rows),
            ("low", np.floor(points.min(axis=(0, 1))) - 1),
            ("high", np.ceil(points.max(axis=(0, 1))) + 2),
            ("cells", (blocks.min(axis=(1, 3)), blocks.max(axis=(1, 3)))),
        ):
            object.__setattr__(self, name, value)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the image it maps."""
        return self.columns.shape


# The spread of colour noise after OpenCV's RGB -> grey conversion, per unit per channel:
# the norm of the luma weights (0.299, 0.587, 0.114).
GREY_NOISE_SCALE = float(np.hypot(np.hypot(0.299, 0.587), 0.114))
PLANE_PHOTOS = (
    "astronaut",
    "coffee",
    "chelsea",
    "rocket",
    "hubble_deep_field",
    "retina",
    "immunohistochemistry",
    "logo",
    "moon",
    "coins",
    "text",
    "cell",
)
# Panels (x of the left edge, y of the top edge, depth z, width, height) [m] and their
# photographs, facing the target between it and the plane (20-25 m ahead at the camera's
# height), spread over the view so that the epipolar lines cross at wide angles: eight large
# ones at 12-16 m, seen from every start, and two small ones at 6-7 m, whose parallax lasts
# to within a few centimetres of the target (the far ones' falls below a pixel at ~0.3 m).
PANELS = (
    ((-11.0, -4.0, 15.0, 4.0, 3.0), "brick"),
    ((-7.0, 0.5, 13.0, 4.0, 3.0), "page"),
    ((-3.0, -5.0, 16.0, 4.0, 3.0), "camera"),
    ((0.5, -1.0, 14.0, 4.0, 3.0), "microaneurysms"),
    ((4.0, -4.5, 15.5, 4.0, 3.0), "grass"),
    ((7.5, 0.0, 13.5, 4.0, 3.0), "gravel"),
    ((-4.5, 3.5, 12.0, 4.0, 3.0), "clock"),
    ((2.5, 3.0, 12.5, 4.0, 3.0), "horse"),
    ((-2.6, 0.6, 6.0, 1.5, 1.2), "stereo_motorcycle"),
    ((1.2, -1.6, 7.0, 1.5, 1.2), "astronaut, mirrored"),
)


@dataclass(frozen=True)
class Face:
    """A textured quadrilateral in the target frame; texture pixel (s, t) sits at
    origin + s / W_t * u_edge + t / H_t * v_edge.

    Parameters
    ----------
    origin : numpy.ndarray
        (3,) a corner [m].
    u_edge : numpy.ndarray
        (3,) the edge along the texture's columns [m].
    v_edge : numpy.ndarray
        (3,) the edge along its rows [m].
    texture : numpy.ndarray
        (H_t, W_t, 3) uint8.
    """

    origin: np.ndarray  # (3,)
    u_edge: np.ndarray  # (3,), along the texture's columns
    v_edge: np.ndarray  # (3,), along its rows
    texture: np.ndarray  # (H_t, W_t, 3) uint8

    @functools.cached_property
    def grey_texture(self) -> np.ndarray:
        """The texture in grey (OpenCV's luma weights), for grey images.

        Returns
        -------
        numpy.ndarray
            (H_t, W_t) uint8.
        """
        return cv2.cvtColor(self.texture, cv2.COLOR_RGB2GRAY)

    def corners(self) -> np.ndarray:
        """The face's corners in order around it.

        Returns
        -------
        numpy.ndarray
            (4, 3) [m].
        """
        o, u, v = self.origin, self.u_edge, self.v_edge
        return np.array([o, o + u, o + u + v, o + v])


@dataclass(frozen=True)
class World:
    """What ``render`` draws.

    Parameters
    ----------
    faces : tuple of Face
        The plane's face first, then the panels.
    plane : Plane
        The scene plane the first face lies on.
    """

    faces: tuple[Face, ...]
    plane: Plane


@functools.cache
def _photo(name: str) -> np.ndarray:
    """A bundled scikit-image photograph as (H, W, 3) uint8 RGB (cached: never modify it)."""
    try:
        import skimage.data
    except ImportError:
        raise InputError(
            "rendered images need scikit-image: pip install 'homovis[images]'"
        ) from None
    if name.endswith(", mirrored"):  # a new texture to SIFT (its descriptors are not mirror
        return _photo(name.removesuffix(", mirrored"))[:, ::-1].copy()  # invariant)
    image = getattr(skimage.data, name)()
    image = np.asarray(image[0] if isinstance(image, tuple) else image)  # a stereo pair: left
    if image.dtype == bool:
        image = image.astype(np.uint8) * 255
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=-1)
    return np.ascontiguousarray(image[..., :3].astype(np.uint8))


def _mosaic(names: tuple[str, ...], columns: int, tile_px: int) -> np.ndarray:
    """The photographs side by side, ``columns`` per row, each resized to a square tile."""
    tiles = [
        cv2.resize(_photo(name), (tile_px, tile_px), interpolation=cv2.INTER_AREA) for name in names
    ]
    rows = [np.concatenate(tiles[i : i + columns], axis=1) for i in range(0, len(tiles), columns)]
    return np.concatenate(rows, axis=0)


def default_world(plane: Plane | None = None) -> World:
    """The plane of the simulation textured over 100 m across and from 25 m above to 15 m below
    the target camera (what every start of the grids sees of it), and the panels facing the
    target.

    Parameters
    ----------
    plane : Plane, optional
        The plane (default ``Plane()``).

    Returns
    -------
    World
    """
    plane = plane or Plane()
    n = np.asarray(plane.normal, dtype=float)
    across = np.array([1.0, 0.0, 0.0])  # the plane's trace on the motion plane is along x
    down = np.cross(n, across)  # in the plane, perpendicular to x ...
    down *= 1.0 if down[1] > 0 else -1.0  # ... and pointing down (y grows downwards)
    foot = -plane.d * n  # the plane's point nearest to the target camera
    origin = foot - 50.0 * across + (-25.0 - foot[1]) / down[1] * down
    texture = _mosaic(PLANE_PHOTOS, 4, 768)
    faces = [Face(origin, 100.0 * across, 40.0 / down[1] * down, texture)]
    for (x, y, z, width, height), name in PANELS:
        panel = cv2.resize(_photo(name), (400, 320), interpolation=cv2.INTER_AREA)
        corner = np.array([x, y, z])
        faces.append(Face(corner, np.array([width, 0.0, 0.0]), np.array([0.0, height, 0.0]), panel))
    return World(tuple(faces), plane)


def render(
    world: World,
    camera: Camera,
    pose: np.ndarray | tuple[float, float, float],
    blur_sigma_px: float = 0.0,
    noise_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
    grayscale: bool = False,
    noise_draws: np.ndarray | None = None,
    pixel_map: PixelMap | None = None,
) -> np.ndarray:
    """The camera's image from ``pose``, or what a lens sees through it (``pixel_map``).

    With ``pixel_map`` each output pixel shows what ``camera``'s image shows at the mapped
    point: a lens's image (``homovis.images.calibration.Lens.distort_map``, with
    ``camera = lens.ideal_camera()``), drawn from the textures in one resampling, as without
    a map, and not by resampling the camera's image (which would blur it twice and leave the
    corners the camera does not see black).

    Gaussian blur and sensor noise are applied after compositing; the noise is
    ``noise_sigma`` times standard normals of the image's shape, ``noise_draws`` (a run's own
    stream) or drawn from ``rng``.  A grey image is drawn from the grey textures directly
    (three times less work than drawing in colour and converting; the two differ by at most
    one grey level before noise, ``tests/images/test_tracking.py``), and its noise is
    scaled by ``GREY_NOISE_SCALE`` so that it has the spread colour noise has once converted.

    Parameters
    ----------
    world : World
        What to draw.
    camera : Camera
        The camera.
    pose : array_like
        (3,) x [m], z [m], phi [rad].
    blur_sigma_px : float
        Gaussian blur [px].
    noise_sigma : float
        Sensor noise per colour channel [grey levels].
    rng : numpy.random.Generator, optional
        The noise's source when ``noise_draws`` is None.
    grayscale : bool
        Return a grey image.
    noise_draws : numpy.ndarray, optional
        Standard normals, (H, W, 3), or (H, W) with ``grayscale``.
    pixel_map : PixelMap, optional
        For each output pixel, the point of ``camera``'s image it shows; the camera's image
        size.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) uint8 RGB, or (H, W) with ``grayscale``.
    """
    pose = require_finite("pose", pose)
    if pose.shape != (3,):
        raise InputError(f"pose must be (x, z, phi), got shape {pose.shape}")
    blur = require_nonnegative("blur_sigma_px", blur_sigma_px)
    noise = require_nonnegative("noise_sigma", noise_sigma)
    if noise > 0 and rng is None and noise_draws is None:
        raise InputError("rng or noise_draws is required when noise_sigma > 0")
    shape = (camera.height, camera.width) if grayscale else (camera.height, camera.width, 3)
    if pixel_map is not None and pixel_map.shape != shape[:2]:
        raise InputError(
            f"pixel_map is for {pixel_map.shape[::-1]} px images, the camera's are "
            f"{shape[1::-1]} (width x height)"
        )
    image: np.ndarray = np.zeros(shape, np.uint8)
    for face in (world.faces[0], *_far_to_near(world.faces[1:], pose)):
        _draw(image, face, camera, pose, pixel_map)
    if blur > 0:
        image = cv2.GaussianBlur(image, (0, 0), blur)
    if noise > 0:
        if noise_draws is None:
            noise_draws = rng.standard_normal(image.shape)  # type: ignore[union-attr]
        elif np.shape(noise_draws) != image.shape:
            raise InputError(
                f"noise_draws must have shape {image.shape}, got {np.shape(noise_draws)}"
            )
        spread = noise * (GREY_NOISE_SCALE if grayscale else 1.0)
        image = np.clip(np.rint(image + spread * noise_draws), 0, 255).astype(np.uint8)
    return image


def face_labels(world: World, camera: Camera, pose: np.ndarray) -> np.ndarray:
    """The face each pixel shows, drawn exactly as ``render`` draws the faces (for checks and
    for labelling matches).

    Parameters
    ----------
    world : World
        What is drawn.
    camera : Camera
        The camera.
    pose : numpy.ndarray
        (3,) x [m], z [m], phi [rad].

    Returns
    -------
    numpy.ndarray of int
        (H, W) index in ``world.faces`` (-1: none).
    """
    pose = require_finite("pose", pose)
    labels = np.zeros((camera.height, camera.width, 3), np.uint8)
    index = {id(face): k for k, face in enumerate(world.faces)}
    for face in (world.faces[0], *_far_to_near(world.faces[1:], pose)):
        flat = np.full_like(face.texture, index[id(face)] + 1)
        _draw(labels, Face(face.origin, face.u_edge, face.v_edge, flat), camera, pose)
    return labels[..., 0].astype(int) - 1


def _in_camera(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Target-frame points (..., 3) in the camera frame of ``pose``: R(phi) (P - c), eq. (1)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rx, ry, rz = points[..., 0] - pose[0], points[..., 1], points[..., 2] - pose[1]
    return np.stack([c * rx + s * rz, ry, -s * rx + c * rz], -1)


def _far_to_near(faces: tuple[Face, ...], pose: np.ndarray) -> list[Face]:
    """The panels in the order they are drawn: the farthest centre first."""
    depth = [float(_in_camera(face.corners().mean(0), pose)[2]) for face in faces]
    return [faces[k] for k in np.argsort(depth)[::-1]]


def _array_from_camera(camera: Camera) -> np.ndarray:
    """Pixel (u, v) centred on the principal point -> array column and row."""
    return np.array(
        [[1.0, 0.0, (camera.width - 1) / 2], [0.0, 1.0, (camera.height - 1) / 2], [0.0, 0.0, 1.0]]
    )


def _draw(
    image: np.ndarray,
    face: Face,
    camera: Camera,
    pose: np.ndarray,
    pixel_map: PixelMap | None = None,
) -> None:
    """Composite one face into ``image`` (in place), masked by its clipped outline; colour
    images take the face's texture, grey ones its grey texture.  Only the outline's bounding
    box is warped (through ``pixel_map`` when given: ``render``)."""
    outline = _clipped(_in_camera(face.corners(), pose))
    if len(outline) < 3:
        return
    to_array = _array_from_camera(camera) @ camera.K
    projected = outline @ to_array.T
    polygon = projected[:, :2] / projected[:, 2:3]
    texture = face.texture if image.ndim == 3 else face.grey_texture
    height, width = texture.shape[:2]
    axes = np.column_stack(
        [
            _in_camera(face.origin + face.u_edge, pose) - _in_camera(face.origin, pose),
            _in_camera(face.origin + face.v_edge, pose) - _in_camera(face.origin, pose),
            _in_camera(face.origin, pose),
        ]
    )
    texture_to_array = to_array @ axes @ np.diag([1.0 / width, 1.0 / height, 1.0])
    if pixel_map is not None:
        _draw_mapped(image, texture, texture_to_array, polygon, pixel_map)
        return
    box = _bounding_box(polygon, np.zeros(2), np.array([image.shape[1], image.shape[0]]))
    if box is None:
        return
    left, top, right, bottom = box
    to_box = np.array([[1.0, 0.0, -left], [0.0, 1.0, -top], [0.0, 0.0, 1.0]])
    size = (right - left, bottom - top)
    warped = cv2.warpPerspective(texture, to_box @ texture_to_array, size, flags=cv2.INTER_LINEAR)
    inside = _polygon_mask(polygon - [left, top], size) > 127
    image[top:bottom, left:right][inside] = warped[inside]


def _draw_mapped(
    image: np.ndarray,
    texture: np.ndarray,
    texture_to_array: np.ndarray,
    polygon: np.ndarray,
    pixel_map: PixelMap,
) -> None:
    """``_draw`` through a pixel map: the output pixels whose mapped points can fall inside the
    polygon take the texture at those points (``cv2.remap``), masked by the polygon's
    anti-aliased mask sampled at the same points."""
    columns, rows = pixel_map.columns, pixel_map.rows
    box = _bounding_box(polygon, pixel_map.low, pixel_map.high)
    if box is None:
        return
    corner, far = np.array(box[:2], float), np.array(box[2:], float)
    (cell_low, cell_high), step = pixel_map.cells, MAP_CELL_PX
    seen = np.all((cell_high >= corner) & (cell_low <= far), axis=-1)  # cells that may see it
    seen_rows, seen_columns = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
    if not len(seen_rows):
        return
    top, bottom = seen_rows[0] * step, min((seen_rows[-1] + 1) * step, columns.shape[0])
    left, right = seen_columns[0] * step, min((seen_columns[-1] + 1) * step, columns.shape[1])
    x, y = columns[top:bottom, left:right], rows[top:bottom, left:right]
    to_texture = np.linalg.inv(texture_to_array)
    depth = to_texture[2, 0] * x + to_texture[2, 1] * y + to_texture[2, 2]
    u = (to_texture[0, 0] * x + to_texture[0, 1] * y + to_texture[0, 2]) / depth
    v = (to_texture[1, 0] * x + to_texture[1, 1] * y + to_texture[1, 2]) / depth
    warped = cv2.remap(texture, u.astype(np.float32), v.astype(np.float32), cv2.INTER_LINEAR)
    size = (int(far[0] - corner[0]), int(far[1] - corner[1]))
    mask = _polygon_mask(polygon - corner, size)
    mask_x, mask_y = (x - corner[0]).astype(np.float32), (y - corner[1]).astype(np.float32)
    inside = cv2.remap(mask, mask_x, mask_y, cv2.INTER_LINEAR) > 127
    image[top:bottom, left:right][inside] = warped[inside]


def _polygon_mask(polygon: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(height, width) uint8 anti-aliased mask of a polygon (array coordinates) [0 or 255]."""
    mask = np.zeros((size[1], size[0]), np.uint8)
    corners = np.round(polygon * 16).astype(np.int32)
    cv2.fillPoly(mask, [corners], 255, cv2.LINE_AA, shift=4)
    return mask


def _bounding_box(
    polygon: np.ndarray, lowest: np.ndarray, highest: np.ndarray
) -> tuple[int, int, int, int] | None:
    """(left, top, right, bottom) of the pixels a polygon (array coordinates) can cover,
    clipped to [lowest, highest) (the image, or what a pixel map covers; integer (column,
    row) values); None if it misses them."""
    low = np.maximum(np.floor(polygon.min(0)) - 1, lowest)
    high = np.minimum(np.ceil(polygon.max(0)) + 2, highest)
    if np.any(high <= low):
        return None
    return int(low[0]), int(low[1]), int(high[0]), int(high[1])


def _clipped(corners: np.ndarray) -> np.ndarray:
    """The polygon (k, 3) in the camera frame clipped to depth >= NEAR_M (Sutherland-Hodgman)."""
    kept = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        a_in, b_in = a[2] >= NEAR_M, b[2] >= NEAR_M
        if a_in:
            kept.append(a)
        if a_in != b_in:
            kept.append(a + (NEAR_M - a[2]) / (b[2] - a[2]) * (b - a))
    return np.array(kept).reshape(-1, 3)
