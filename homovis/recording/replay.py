"""What a replay reads back from a recording: the run's description and its target image.

``homovis track run.mcap run.mcap`` measures a recorded run's images again: the target image
comes from ``/homovis/target_image``, the camera from ``/camera/camera_info``
(``homovis.images.sources.bag_lens``), the epipole fits' seed from ``/homovis/run``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from homovis.core.validation import InputError
from homovis.images.sources import decoded_image, is_bag, topic_messages
from homovis.recording.topics import RUN_TOPIC, TARGET_IMAGE_TOPIC


def recorded_run(path: str | Path) -> dict | None:
    """A recording's ``/homovis/run`` description.

    Parameters
    ----------
    path : str or pathlib.Path
        A bag or MCAP file (anything else: None).

    Returns
    -------
    dict or None
        None when it is not a homovis recording.
    """
    if not is_bag(path):
        return None
    for _, message in topic_messages(path, RUN_TOPIC):
        return json.loads(message.data)
    return None


def recorded_target(path: Path) -> np.ndarray:
    """A recording's target image.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    numpy.ndarray
        (H, W) or (H, W, 3) uint8.

    Raises
    ------
    InputError
        When the recording has no target image.
    """
    for msgtype, message in topic_messages(path, TARGET_IMAGE_TOPIC):
        return decoded_image(message, msgtype)
    raise InputError(f"{path}: no target image ({TARGET_IMAGE_TOPIC}) in this recording")
