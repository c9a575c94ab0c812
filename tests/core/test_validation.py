"""The boundary checks of ``homovis.core.validation``."""

import pytest

from homovis.controllers.paper_law import Controller as PaperLaw
from homovis.core.validation import InputError, require_choice


def test_a_choice_outside_the_names_allowed_names_the_parameter_the_names_and_the_value():
    assert require_choice("law", "published", ["published", "rederived"]) == "published"
    with pytest.raises(InputError) as raised:
        require_choice("law", "printed", ["published", "rederived"])
    assert str(raised.value) == "law must be one of ['published', 'rederived'], got 'printed'"


@pytest.mark.parametrize("value", [["published"], {"law": "published"}, 3, None])
def test_a_choice_that_is_not_a_name_is_a_user_error_not_a_type_error(value):
    # Before require_choice, a list given as the law reached ``value in dict`` and raised
    # TypeError (unhashable): the command line would have shown a traceback for a user error.
    with pytest.raises(InputError, match=r"law must be one of \['published', 'rederived'\]"):
        PaperLaw(law=value)
