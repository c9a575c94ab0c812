"""Command line: ``homovis simulate``, ``reproduce``, ``measure`` and ``notebooks``.

Holds the parser and entry point (``main``), ``homovis measure`` (``measure``), the
documentation site with the notebooks executed (``notebooks``), and what every subcommand
checks before any work and its exit codes (``boundary``).

Import rule: ``cli`` is the top layer; nothing in homovis imports it.
"""
