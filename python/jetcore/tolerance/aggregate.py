"""Streaming statistics of a study's outputs that do not depend on the order or the grouping of
the samples: the same samples give bit-identical results whatever the chunk size, scheduler or
order in which chunks finish (docs/tolerance.md, "Aggregation").

- :class:`ExactSums`: sums of float64 columns, exact. Every double is ``m * 2**(e - 53)`` with
  an integer ``m``; the mantissas of one column and exponent are added as integers (Python ints
  across chunks), so the sum is exact and any order of additions gives the same integers. The
  mean is the exact sum over n, rounded once.
- :class:`QuantileSketch`: counts per bucket of the values' IEEE-754 bit patterns (the sign,
  the exponent and the :data:`MANTISSA_BITS` leading mantissa bits): integer counts, merged
  exactly in any order. A quantile is the bucket of its order statistic, reported as the
  bucket's midpoint clipped to the column's exact minimum and maximum: within a relative
  :data:`QUANTILE_REL_RESOLUTION` of the exact order statistic. Memory: one count per occupied
  bucket, at most ``2**MANTISSA_BITS`` per octave the values span, whatever the number of samples.
- :class:`StreamingStats`: count, mean, standard deviation (of the deviations from a fixed shift,
  so that the squares do not cancel), minimum, maximum and quantiles per column; NaN values
  (a sample that failed or a quantity a run does not define) are left out and counted.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Dict, List, Optional, Sequence

import numpy as np

__all__ = ["ExactSums", "QuantileSketch", "StreamingStats", "MANTISSA_BITS", "QUANTILE_REL_RESOLUTION",
           "QUANTILE_LEVELS"]

#: Leading mantissa bits that tell two buckets of the quantile sketch apart.
MANTISSA_BITS = 12
#: A reported quantile lies within this relative distance of the exact order statistic.
QUANTILE_REL_RESOLUTION = 2.0 ** -(MANTISSA_BITS + 1)
#: The quantile levels of a study's report (keys "0.01", ... in JSON).
QUANTILE_LEVELS = (0.01, 0.05, 0.5, 0.95, 0.99)

_SHIFT = 52 - MANTISSA_BITS
_HALF = 26  # mantissas are added as two 26/27-bit halves: no int64 overflow below 2**36 values
_EXP_OFFSET = 1100  # frexp exponents of doubles lie in [-1073, 1024]
_EXP_SPAN = 2200
_KEY_OFFSET = 1 << (63 - _SHIFT)  # bucket keys lie in [-2**23, 2**23)
_KEY_SPAN = 1 << (64 - _SHIFT)


def _grouped_sums(keys: np.ndarray, values: np.ndarray):
    """(distinct keys, per-key sums) of int64 ``values``: sorted once, summed by reduceat."""
    order = np.argsort(keys, kind="stable")
    k, v = keys[order], values[order]
    starts = np.concatenate(([0], np.flatnonzero(np.diff(k)) + 1)) if k.size else np.zeros(0, dtype=np.intp)
    return k[starts], np.add.reduceat(v, starts) if k.size else v


class ExactSums:
    """Exact sums of the finite values of ``n_columns`` float64 columns (NaN left out)."""

    def __init__(self, n_columns: int) -> None:
        self.n_columns = int(n_columns)
        self._totals: Dict[int, int] = {}  # column * _EXP_SPAN + exponent offset -> integer sum

    def add(self, values: np.ndarray) -> None:
        """Add the rows of a 2-D array (n, n_columns); NaN entries are skipped."""
        v = np.asarray(values, dtype=np.float64).reshape(-1, self.n_columns)
        cols = np.broadcast_to(np.arange(self.n_columns, dtype=np.int64), v.shape)
        ok = ~np.isnan(v)
        f, e = np.frexp(v[ok])
        mant = (f * 2.0 ** 53).astype(np.int64)  # exact: f has 53 significant bits
        keys = cols[ok] * _EXP_SPAN + (e.astype(np.int64) + _EXP_OFFSET)
        k_hi, s_hi = _grouped_sums(keys, mant >> _HALF)
        _, s_lo = _grouped_sums(keys, mant & ((1 << _HALF) - 1))
        for key, hi, lo in zip(k_hi.tolist(), s_hi.tolist(), s_lo.tolist()):
            self._totals[key] = self._totals.get(key, 0) + (hi << _HALF) + lo

    def merge(self, other: "ExactSums") -> None:
        for key, total in other._totals.items():
            self._totals[key] = self._totals.get(key, 0) + total

    def exact(self) -> List[Fraction]:
        """The exact sum of every column, as a fraction (a dyadic rational)."""
        out = [Fraction(0)] * self.n_columns
        for key, total in self._totals.items():
            col, e = divmod(key, _EXP_SPAN)
            out[col] += Fraction(total) * Fraction(2) ** (e - _EXP_OFFSET - 53)
        return out


def _bucket_keys(v: np.ndarray) -> np.ndarray:
    """Monotone bucket keys of finite doubles from their bit patterns (sign, exponent, leading
    mantissa bits); -0.0 and +0.0 share bucket 0."""
    v = np.where(v == 0.0, 0.0, v)
    bits = np.abs(v).view(np.int64) >> _SHIFT
    return np.where(v < 0, -bits - 1, bits)


def _bucket_midpoint(key: int) -> float:
    """The middle of the doubles of one bucket (0 for the bucket of zero)."""
    if key in (0, -1):
        return 0.0
    mag = key if key > 0 else -key - 1
    lo = np.array([mag << _SHIFT], dtype=np.int64).view(np.float64)[0]
    hi = np.array([((mag + 1) << _SHIFT) - 1], dtype=np.int64).view(np.float64)[0]
    mid = float(lo) / 2 + float(hi) / 2
    return mid if key > 0 else -mid


class QuantileSketch:
    """Bucket counts of ``n_columns`` float64 columns (NaN left out); see the module docstring."""

    def __init__(self, n_columns: int) -> None:
        self.n_columns = int(n_columns)
        self._keys = np.zeros(0, dtype=np.int64)  # column * _KEY_SPAN + bucket key + _KEY_OFFSET, sorted
        self._counts = np.zeros(0, dtype=np.int64)

    def _merge_counts(self, keys: np.ndarray, counts: np.ndarray) -> None:
        all_keys = np.concatenate((self._keys, keys))
        all_counts = np.concatenate((self._counts, counts))
        self._keys, self._counts = _grouped_sums(all_keys, all_counts)

    def add(self, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=np.float64).reshape(-1, self.n_columns)
        cols = np.broadcast_to(np.arange(self.n_columns, dtype=np.int64), v.shape)
        ok = ~np.isnan(v)
        keys = cols[ok] * _KEY_SPAN + _bucket_keys(v[ok]) + _KEY_OFFSET
        self._merge_counts(*np.unique(keys, return_counts=True))

    def merge(self, other: "QuantileSketch") -> None:
        self._merge_counts(other._keys, other._counts)

    @property
    def n_buckets(self) -> int:
        return int(self._keys.size)

    def quantiles(self, levels: Sequence[float], lows: Sequence[float], highs: Sequence[float]) -> List[List[Optional[float]]]:
        """Per level, per column: the bucket of the order statistic of rank ceil(q n) (the
        inverted empirical CDF, numpy's ``method="inverted_cdf"``), its midpoint clipped to the
        column's minimum and maximum; None for a column without values."""
        cols = self._keys // _KEY_SPAN
        out = [[None] * self.n_columns for _ in levels]
        for c in range(self.n_columns):
            sel = cols == c
            counts = self._counts[sel]
            if not counts.size:
                continue
            keys = self._keys[sel] - c * _KEY_SPAN - _KEY_OFFSET
            cum = np.cumsum(counts)
            for i, q in enumerate(levels):
                rank = max(1, math.ceil(q * int(cum[-1])))
                key = int(keys[np.searchsorted(cum, rank)])
                out[i][c] = min(max(_bucket_midpoint(key), lows[c]), highs[c])
        return out


class StreamingStats:
    """Per-column count, mean, std, min, max and quantiles of a stream of (n, n_columns) blocks.
    ``shift`` (per column, e.g. the nominal design's outputs) is subtracted before squaring."""

    def __init__(self, n_columns: int, shift: Optional[Sequence[float]] = None) -> None:
        self.n_columns = int(n_columns)
        s = np.zeros(self.n_columns) if shift is None else np.asarray(shift, dtype=np.float64).reshape(self.n_columns)
        self.shift = np.where(np.isfinite(s), s, 0.0)
        self.count = np.zeros(self.n_columns, dtype=np.int64)
        self.low = np.full(self.n_columns, np.inf)
        self.high = np.full(self.n_columns, -np.inf)
        self._sum = ExactSums(self.n_columns)
        self._sum_sq = ExactSums(self.n_columns)
        self.sketch = QuantileSketch(self.n_columns)

    def add(self, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=np.float64).reshape(-1, self.n_columns)
        v = np.where(np.isfinite(v), v, np.nan)  # an infinite output counts as missing
        d = v - self.shift
        self.count += np.sum(~np.isnan(v), axis=0)
        with np.errstate(invalid="ignore"):
            if v.shape[0]:
                self.low = np.fmin(self.low, np.nanmin(np.where(np.isnan(v), np.inf, v), axis=0))
                self.high = np.fmax(self.high, np.nanmax(np.where(np.isnan(v), -np.inf, v), axis=0))
        self._sum.add(d)
        self._sum_sq.add(d * d)
        self.sketch.add(v)

    def merge(self, other: "StreamingStats") -> None:
        if not np.array_equal(self.shift, other.shift):
            raise ValueError("only statistics with the same shift merge")
        self.count += other.count
        self.low = np.fmin(self.low, other.low)
        self.high = np.fmax(self.high, other.high)
        self._sum.merge(other._sum)
        self._sum_sq.merge(other._sum_sq)
        self.sketch.merge(other.sketch)

    def mean(self) -> List[Optional[float]]:
        s1 = self._sum.exact()
        return [None if n == 0 else float(Fraction(float(sh)) + s / int(n))
                for sh, s, n in zip(self.shift, s1, self.count)]

    def std(self) -> List[Optional[float]]:
        """The sample standard deviation (n - 1 in the denominator; None below two values)."""
        s1, s2 = self._sum.exact(), self._sum_sq.exact()
        out: List[Optional[float]] = []
        for a, b, n in zip(s1, s2, self.count):
            n = int(n)
            out.append(None if n < 2 else math.sqrt(max(0.0, float((b - a * a / n) / (n - 1)))))
        return out

    def quantiles(self, levels: Sequence[float] = QUANTILE_LEVELS) -> Dict[str, List[Optional[float]]]:
        qs = self.sketch.quantiles(levels, self.low.tolist(), self.high.tolist())
        return {f"{q:g}": row for q, row in zip(levels, qs)}
