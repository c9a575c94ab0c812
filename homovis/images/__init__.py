"""Images: camera images in, the same measurement as ``homovis.vision`` out.

Holds feature detection, matching and the dominant plane (``pair``), the plane's
homography refined on the images themselves (``plane_alignment``) and the renderer of the
textured world (``rendering``).

Import rule: ``images`` imports ``vision``, ``model``, ``core`` and ``generated``; never
``controllers`` or ``sim``.
"""
