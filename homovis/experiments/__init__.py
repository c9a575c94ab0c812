"""Experiments: each module runs one study and returns plain data (figures: ``homovis.figures``).

Import rule: ``experiments`` imports ``sim`` and every layer below it; never ``figures``,
``studies`` or ``cli``.
"""
