"""Vision: point matches in, homography, epipoles and the angles phi, phi_t out.

Holds the Numba-compiled frame kernels (``kernels``), the homography fits (``homography``),
the plane-parallax epipoles (``epipoles``), the one-frame measurement (``frame``), OpenCV's
homography decomposition (``decomposition``), the plane fit's first-order covariance and the
pixel noise its residual implies (``covariance``) and the match limits a frame must meet
(``limits``).

Import rule: ``vision`` imports ``model``, ``core`` and ``generated`` only.
"""
