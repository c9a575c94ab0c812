"""What the command line checks before any work starts, and what its exit codes mean.

* Every output (``--json``, ``--plot``, ``--out``, ``--html``) is checked before a run: its
  folder must exist (or, for an output folder, the nearest existing one above it must be a
  writable folder), and a figure's format must be one Matplotlib can write.
* Negative numbers in any notation (``-1e1``, ``-.5``, ``-inf``) are arguments, not options.
* ``EXIT_CODES`` lists each subcommand's codes; every subcommand's ``--help`` shows them.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from homovis.core.validation import InputError

BAD_INPUT = 2
VALIDATED = "with --validate: every input valid, nothing run"
EXIT_CODES: dict[str, dict[str, int]] = {
    "simulate": {"the run finished": 0, VALIDATED: 0, "bad input, one line": BAD_INPUT},
    "reproduce": {"every study written": 0, VALIDATED: 0, "bad input, one line": BAD_INPUT},
    "measure": {
        "valid measurement": 0,
        VALIDATED: 0,
        "bad input, one line": BAD_INPUT,
        "no valid measurement (no usable H)": 3,
        "H, h13, h33 and phi measured, phi_t not (no parallax)": 4,
    },
    "track": {
        "valid measurement on the last frame": 0,
        VALIDATED: 0,
        "bad input, one line": BAD_INPUT,
        "no valid measurement on the last frame (no usable H)": 3,
        "H, h13, h33 and phi measured on the last frame, phi_t not (no parallax)": 4,
    },
    "notebooks": {"the site was built": 0, VALIDATED: 0, "bad input, one line": BAD_INPUT},
}
VALIDATE_HELP = "check every input (values, files, output paths) and exit without running"
BUG = "any other exit code with a traceback is a bug"
# argparse takes "-1e1" for an option: it knows negative numbers only as -12 and -1.5.
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf(inity)?$", re.I)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) and negative numbers in any notation.

    Parameters
    ----------
    *args, **kwargs
        As for ``argparse.ArgumentParser``.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER  # what argparse consults

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(BAD_INPUT, f"{self.prog}: error: {message}\n")


def exit_codes_epilog(command: str) -> str:
    """The help text's last paragraph: the subcommand's exit codes.

    Parameters
    ----------
    command : str
        A key of ``EXIT_CODES``.

    Returns
    -------
    str
    """
    codes = "; ".join(f"{code}: {meaning}" for meaning, code in EXIT_CODES[command].items())
    return f"Exit codes: {codes}; {BUG}."


def checked_output_file(option: str, path: Path | None, formats: tuple[str, ...] = ()) -> None:
    """Check an output file before any work.

    Parameters
    ----------
    option : str
        The option that names it, for the message.
    path : pathlib.Path or None
        The file (None: not asked for).
    formats : tuple of str
        The suffixes allowed (empty: any).

    Raises
    ------
    InputError
        If its folder is missing or not writable, it is a folder, or its suffix is not one of
        ``formats``.
    """
    if path is None:
        return
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{option}: the folder {str(folder)!r} does not exist")
    if path.is_dir() or not os.access(folder, os.W_OK):
        raise InputError(f"{option}: cannot write {str(path)!r}")
    suffix = path.suffix.lower().lstrip(".")
    if formats and suffix not in formats:
        raise InputError(f"{option}: .{suffix} is not a format it writes ({', '.join(formats)})")


def checked_output_folder(option: str, path: Path) -> None:
    """Check an output folder before any work: it, or the nearest existing folder above it,
    must be a writable folder.

    Parameters
    ----------
    option : str
        The option that names it, for the message.
    path : pathlib.Path
        The folder.

    Raises
    ------
    InputError
        If that is not so.
    """
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK):
        raise InputError(f"{option}: cannot create or write the folder {str(path)!r}")


def figure_formats() -> tuple[str, ...]:
    """The formats Matplotlib writes figures in (``--plot``).

    Returns
    -------
    tuple of str
        File suffixes, e.g. ``png``, ``pdf``, ``svg``.
    """
    from matplotlib.figure import Figure

    return tuple(sorted(Figure().canvas.get_supported_filetypes()))
