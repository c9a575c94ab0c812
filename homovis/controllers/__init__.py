"""Controllers: what a controller is told each frame, what it returns, and every built-in law.

Holds the controller contract (``interface``: ``FrameRecord``, ``Command``,
``ControlContext`` and the protocols), the registry (``registry``), the paper's laws
(``paper_law``), the baselines (``pose_regulation``, ``epipolar``), the wide-basin law
(``extended``), the desired trajectories of Section IV-C (``trajectories``), the scan of
det L (``singularity``) and the sampled-data design (``sampled_design``).

Import rule: ``controllers`` imports ``vision``, ``model``, ``core`` and ``generated``; never
``images`` or ``sim``.
"""
