"""Core: the small pieces every other layer uses.

Holds input validation (``validation``), angle laws compiled as NumPy ufuncs (``angles``),
generated functions as NumPy or CasADi callables (``backends``) and per-run random streams
(``streams``).

Import rule: ``core`` imports only ``homovis.generated`` and third-party libraries.
"""
