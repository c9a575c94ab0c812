"""Simulation: the sampled closed loop and everything it is run with.

Holds the loop and its settings and result (``simulation``), the measurement sources
(``sources``: exact and simulated images; ``rendered_source``: rendered images), the
continuous loop as a CasADi ODE (``casadi_loop``) and as a python-control system
(``nlsys_loop``), per-run metrics (``run_metrics``), settings as JSON (``settings_io``) and
sweeps over an executor (``sweeps``).

Import rule: ``sim`` imports ``controllers``, ``images`` and every layer below them; never
``experiments``, ``figures``, ``studies`` or ``cli``.
"""
