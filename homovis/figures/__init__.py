"""Figures: Matplotlib figures, one module per family; each takes study data and returns a
Figure (``interactive`` holds the notebooks' "Try it" controls).

Import rule: ``figures`` imports ``experiments`` and every layer below it; never ``studies``
or ``cli``.
"""
