"""Command line: ``homovis simulate``, ``reproduce``, ``measure`` and ``notebooks``.

Holds the parser and entry point (``main``), ``homovis measure`` (``measure``) and the
notebook export (``notebooks``).

Import rule: ``cli`` is the top layer; nothing in homovis imports it.
"""
