import math

import numpy as np
import pytest

from base_placement.core import validate
from base_placement.core.errors import InvalidParameterError


@pytest.mark.parametrize("value, message", [
    (True, "must be a number, got true"), ("0.5", "must be a number, got the text '0.5'"),
    (None, "must be a number, got null"), ([1], "must be a number, got a list"),
    (10**400, "must be a number a float can hold"), (math.nan, "must be finite"),
    (math.inf, "must be finite"),
], ids=["bool", "text", "null", "list", "huge-int", "nan", "inf"])
def test_real_refuses_what_is_not_a_finite_number(value, message):
    with pytest.raises(InvalidParameterError, match=f"^x {message}"):
        validate.real(value, "x")


def test_real_bounds_and_types():
    assert validate.real(np.float32(0.5), "x") == 0.5 and type(validate.real(3, "x")) is float
    with pytest.raises(InvalidParameterError, match="at least 0"):
        validate.real(-1, "x", minimum=0)
    with pytest.raises(InvalidParameterError, match="at most 1"):
        validate.real(2, "x", maximum=1)
    with pytest.raises(InvalidParameterError, match="must be positive"):
        validate.positive(0.0, "x")


def test_integer():
    assert validate.integer(10.0, "k") == 10 and validate.integer(np.int64(3), "k") == 3
    for bad in (2.5, "3", True, 2**63, math.nan):
        with pytest.raises(InvalidParameterError, match="^k must be an integer"):
            validate.integer(bad, "k")
    with pytest.raises(InvalidParameterError, match="in 0..5"):
        validate.integer(9, "k", minimum=0, maximum=5)


def test_boolean_accepts_only_booleans_and_yaml_words():
    assert validate.boolean(np.bool_(True), "b") is True
    assert [validate.boolean(w, "b") for w in ("yes", "No", "TRUE", "off")] == [True, False, True, False]
    for bad in ("maybe", "", 1, 0.0, None, [True]):
        with pytest.raises(InvalidParameterError, match="^b must be true or false"):
            validate.boolean(bad, "b")
    assert validate.boolean(1, "negate", allow_01=True) is True
    with pytest.raises(InvalidParameterError, match="or 0 or 1"):
        validate.boolean(2, "negate", allow_01=True)
