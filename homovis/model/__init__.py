"""Model: the robot, its camera and the world it sees, without any estimation.

Holds the pinhole camera and its defaults (``camera``), the random planar scene
(``scene``), the robot's exact zero-order-hold motion (``world``), the true homography,
epipoles and bearing of a pose (``truth``) and simulated views with noise and wrong matches
(``views``).

Import rule: ``model`` imports ``core`` and ``generated`` only.
"""
