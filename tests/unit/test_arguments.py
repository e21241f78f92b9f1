"""The argument checks (jetcore/arguments.py): the scalar fast path of a range check answers as the
array check does, at the ends, open or closed, and for NaN and infinities."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from jetcore import arguments as arg

ENDS = st.one_of(st.none(), st.sampled_from([0.0, -1.0, 1.0, 2.5]))
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, -1.0, 1.0, 2.5]))


@given(VALUES, ENDS, ENDS, st.booleans(), st.booleans())
def test_a_float_is_in_range_exactly_when_the_array_check_says_so(v, lo, hi, lo_open, hi_open):
    inside = bool(arg.Range(lo, hi, lo_open, hi_open).contains(np.array([v]))[0])
    if inside:
        assert arg.in_range("x", v, lo, hi, lo_open=lo_open, hi_open=hi_open) == v
    else:
        with pytest.raises(ValueError, match="x = .* is outside the allowed range"):
            arg.in_range("x", v, lo, hi, lo_open=lo_open, hi_open=hi_open)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_real_refuses_what_is_not_finite(value):
    with pytest.raises(ValueError, match="not a finite number"):
        arg.real("zeta", value)


def test_real_names_the_open_end_it_refuses():
    with pytest.raises(ValueError, match=r"zeta = 0 is outside the allowed range \(0, inf\)"):
        arg.real("zeta", 0.0, 0.0, lo_open=True)
    assert arg.real("zeta", np.float64(0.5), 0.0, 1.0) == 0.5
