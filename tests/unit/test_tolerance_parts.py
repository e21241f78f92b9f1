"""The parts of a tolerance study that make it reproducible: exact, order- and grouping-free
streaming statistics, samples that depend on their index only, and spreads turned into ranges
with clear errors (jetcore.tolerance; docs/tolerance.md)."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, strategies as st

from jetcore.models import registry
from jetcore.tolerance.aggregate import QUANTILE_LEVELS, QUANTILE_REL_RESOLUTION, ExactSums, QuantileSketch, StreamingStats
from jetcore.tolerance.sampling import SAMPLE_BLOCK, MonteCarloSampler, SaltelliSampler, Space, chunk_bounds
from jetcore.tolerance.spreads import parse_spread, spread_space

finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e200, max_value=1e200)


def split(values, cuts, order):
    """``values`` cut at ``cuts`` into pieces, in the order ``order`` (a permutation seed)."""
    edges = sorted({0, len(values), *[c % (len(values) + 1) for c in cuts]})
    pieces = [values[a:b] for a, b in zip(edges, edges[1:])]
    np.random.default_rng(order).shuffle(pieces)
    return pieces


@given(st.lists(finite, min_size=1, max_size=200), st.lists(st.integers(0, 10 ** 6), max_size=8), st.integers(0, 99))
def test_exact_sums_are_exact_in_any_grouping_and_order(values, cuts, order):
    acc = ExactSums(1)
    for piece in split(values, cuts, order):
        acc.add(np.asarray(piece, dtype=float).reshape(-1, 1))
    assert acc.exact()[0] == sum((Fraction(v) for v in values), Fraction(0))
    assert float(acc.exact()[0]) == math.fsum(values)  # fsum: the correctly rounded sum


@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=300),
       st.lists(st.integers(0, 10 ** 6), max_size=8), st.integers(0, 99))
def test_quantiles_are_within_their_resolution_and_do_not_depend_on_the_grouping(values, cuts, order):
    whole = StreamingStats(1)
    whole.add(np.asarray(values).reshape(-1, 1))
    parts = [StreamingStats(1) for _ in range(3)]
    for k, piece in enumerate(split(values, cuts, order)):
        parts[k % 3].add(np.asarray(piece, dtype=float).reshape(-1, 1))
    merged = parts[0]
    merged.merge(parts[1])
    merged.merge(parts[2])
    assert merged.quantiles() == whole.quantiles()
    assert merged.mean() == whole.mean() and merged.std() == whole.std()
    for q in QUANTILE_LEVELS:
        exact = float(np.quantile(values, q, method="inverted_cdf"))
        got = whole.quantiles()[f"{q:g}"][0]
        assert abs(got - exact) <= QUANTILE_REL_RESOLUTION * abs(exact) + 1e-300, (q, got, exact)


def test_mean_and_std_match_numpy_without_cancellation():
    rng = np.random.default_rng(3)
    x = 1e6 + rng.normal(0.0, 1e-3, size=(5000, 2))  # a small spread on a large value
    s = StreamingStats(2, shift=[1e6, 1e6])
    for a, b in chunk_bounds(len(x), 333):
        s.add(x[a:b])
    np.testing.assert_allclose(s.mean(), x.mean(axis=0), rtol=1e-15)
    np.testing.assert_allclose(s.std(), x.std(axis=0, ddof=1), rtol=1e-9)


def test_missing_values_are_left_out_and_counted():
    s = StreamingStats(2)
    s.add(np.array([[1.0, np.nan], [3.0, np.inf], [5.0, 2.0]]))
    assert s.count.tolist() == [3, 1]
    assert s.mean() == [3.0, 2.0] and s.std()[1] is None
    q = QuantileSketch(1)
    assert q.quantiles([0.5], [math.inf], [-math.inf]) == [[None]]


SPACE = Space(("a", "b", "c"), (1.0, 2.0, 3.0), (0.5, 1.0, 2.0), (1.5, 3.0, 4.0))


@given(st.integers(0, 3 * SAMPLE_BLOCK), st.integers(0, 3 * SAMPLE_BLOCK))
def test_monte_carlo_rows_depend_on_their_index_only(a, b):
    start, stop = sorted((a, b))
    sampler = MonteCarloSampler(SPACE, 3 * SAMPLE_BLOCK, seed=11)
    whole = sampler.rows(0, 3 * SAMPLE_BLOCK)
    assert np.array_equal(sampler.rows(start, stop), whole[start:stop])
    assert np.all((whole >= SPACE.low) & (whole < SPACE.high))
    assert not np.array_equal(MonteCarloSampler(SPACE, 10, seed=12).rows(0, 10), whole[:10])


def test_saltelli_sample_size_and_power_of_two():
    s = SaltelliSampler(SPACE, 64, seed=1)
    assert s.n_rows == 64 * (3 + 2)
    assert np.array_equal(s.chunk_source(10, 30).rows(10, 30), s.rows(10, 30))
    with pytest.raises(ValueError, match="power of two"):
        SaltelliSampler(SPACE, 100, seed=1)


GAS = registry.kind("gas")


def test_a_spread_is_clipped_to_the_allowed_range():
    model = GAS.default_model()
    space = spread_space(GAS, model, {"xi": 0.9, "g5": 0.1, "a_fo_m2": 0.05})
    assert space.low[0] == pytest.approx(0.055) and space.high[0] == 1.0  # xi is at most 1
    assert space.low[1] == pytest.approx(-0.4125) and space.high[1] == pytest.approx(-0.3375)  # a negative value
    assert space.nominal[2] == model.value_of("a_fo_m2")


@pytest.mark.parametrize("spreads, message", [
    ({"nope": 0.1}, "unknown parameter 'nope'.*g4, g5, xi"),
    ({"g4": 1.0}, r"outside \(0, 1\)"),
    ({"g4": -0.1}, r"outside \(0, 1\)"),
    ({"g4": "x"}, "not a number"),
    ({"g1_minus": 0.1}, "is 0 in the study's model"),
    ({}, "at least one spread"),
])
def test_bad_spreads_are_clear_errors(spreads, message):
    with pytest.raises(ValueError, match=message):
        spread_space(GAS, GAS.default_model(), spreads)


@pytest.mark.parametrize("text, message", [("g4", "expected NAME=REL"), ("=0.1", "expected NAME=REL"),
                                           ("g4=nan", "not a finite number"), ("g4=2", r"outside \(0, 1\)")])
def test_bad_spread_texts(text, message):
    with pytest.raises(ValueError, match=message):
        parse_spread(text)
    assert parse_spread(" g4 = 0.05") == ("g4", 0.05)
