"""What the notebooks' "Try it" cells call: sliders when ipywidgets is installed, plain values
otherwise."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def try_it(
    function: Callable[..., None],
    small: bool,
    otherwise: Callable[[], None] | None = None,
    **controls: Any,
) -> None:
    """Controls for ``function``'s keyword arguments — ``(low, high, step)`` for a slider, a
    list for a menu — when ipywidgets is installed and the budget is full; otherwise
    ``otherwise()``, or one call with the function's own defaults (the plain values the cell
    shows).

    Parameters
    ----------
    function : callable
        What the cell calls.
    small : bool
        The notebook's small budget (no widgets).
    otherwise : callable, optional
        What to call instead of the widgets.
    **controls
        Per keyword argument: (low, high, step) for a slider, a list for a menu.
    """
    try:
        import ipywidgets
    except ImportError:
        ipywidgets = None
    if ipywidgets is None or small:
        (otherwise or function)()
        return
    ipywidgets.interact(function, **controls)
