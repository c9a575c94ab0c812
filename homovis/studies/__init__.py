"""Studies: ``homovis reproduce``: what each study runs and what it reports.

Holds the report's sections and writer (``report``), the studies in report order
(``catalogue``, with ``wide_basin`` and ``rendered`` as modules of their own) and the
orchestration (``reproduce``).

Import rule: ``studies`` imports ``figures``, ``experiments`` and every layer below; never
``cli``.
"""
