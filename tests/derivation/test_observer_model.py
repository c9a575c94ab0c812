"""The observer's symbolic model (``derivation/observer.py``) reduces to eq. (3), the target
bearing and the rigid model's rates."""

from __future__ import annotations

import pytest
import sympy as sp

from derivation import observer


@pytest.mark.parametrize("name", list(observer.checks()))
def test_the_scaled_model_is_the_papers(name):
    assert sp.simplify(observer.checks()[name]) == 0
