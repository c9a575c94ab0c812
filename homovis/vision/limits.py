"""What a frame must have for its measurement to be used: the match counts and plane fit.

A frame with fewer than ``MIN_PLANE_MATCHES`` plane matches or ``MIN_OFFPLANE_MATCHES``
off-plane matches in view is ``TOO_FEW_POINTS``; one whose H fits its plane matches worse
than ``MAX_PLANE_RMS_PX`` (RMS) is ``BAD_HOMOGRAPHY``.  A normal frame's RMS is 1.5-1.7
sigma (noise in both images; median over frames at the paper's starts, bounded in the
vision tests), so 5 px passes sigma below about 3 px.
"""

MIN_PLANE_MATCHES = 4  # a homography needs four points
MIN_OFFPLANE_MATCHES = 2  # two parallax lines meet at the epipole
MAX_PLANE_RMS_PX = 5.0  # [px]
