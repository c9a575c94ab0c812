"""Every built-in controller, imported here so that the registry (``homovis.control``) lists them.

* ``published``, ``rederived``: the paper's law (``homovis.controller``);
* ``decomposition``, ``pose-oracle``: the polar-coordinate pose regulator on the pose from
  OpenCV's decomposition of H, or on the true pose (``homovis.pose_regulation``);
* ``epipolar``: the epipole-based scheme (``homovis.epipolar``);
* ``extended``: the wide-basin homography law (``homovis.extended``).
"""

from homovis import controller, epipolar, extended, pose_regulation

__all__ = ["controller", "epipolar", "extended", "pose_regulation"]
