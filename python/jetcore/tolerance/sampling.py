"""The samples of a study, each a function of the seed and its own index only, so that any chunk
of rows is the same whoever computes it and however the rows are split (docs/tolerance.md).

- Monte Carlo (:class:`MonteCarloSampler`): uniform over each parameter's range, in blocks of
  :data:`SAMPLE_BLOCK` rows; block ``b`` draws from numpy's PCG64 seeded by
  ``SeedSequence(seed, spawn_key=(b,))``. A chunk draws the blocks it overlaps; nothing is
  stored, so memory does not grow with the number of samples.
- Saltelli/Sobol (:class:`SaltelliSampler`): SALib's ``sobol.sample`` (scrambled Sobol' sequence,
  seeded, first and total order: N (D + 2) rows for N base samples and D parameters), made once
  and sliced; the analysis needs every row's output anyway (:mod:`jetcore.tolerance.sobol`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List

import numpy as np

from jetcore import arguments as arg

__all__ = ["Space", "MonteCarloSampler", "SaltelliSampler", "RowSlice", "chunk_bounds", "SAMPLE_BLOCK", "METHODS"]

#: Rows per Monte Carlo block (fixed: it must not depend on the chunk size).
SAMPLE_BLOCK = 1024
#: The sampling methods.
METHODS = ("montecarlo", "sobol")


@dataclass(frozen=True)
class Space:
    """The parameters that vary, each uniform over ``[low, high)``; ``nominal`` is the design
    value of each (the report's reference, the shift of the streaming variance)."""

    names: tuple
    nominal: tuple
    low: tuple
    high: tuple

    def __post_init__(self) -> None:
        if not self.names:
            raise ValueError("a study needs at least one parameter that varies")
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"a parameter varies twice: {', '.join(self.names)}")
        if not len(self.names) == len(self.nominal) == len(self.low) == len(self.high):
            raise ValueError("names, nominal, low and high must have one value per parameter")
        for n, a, b in zip(self.names, self.low, self.high):
            if not (np.isfinite(a) and np.isfinite(b) and a < b):
                raise ValueError(f"{n}: the range [{a:g}, {b:g}] must be finite and increasing")

    @property
    def dimension(self) -> int:
        return len(self.names)

    def scale(self, unit: np.ndarray) -> np.ndarray:
        """Points of the unit cube mapped onto the ranges."""
        lo, hi = np.asarray(self.low), np.asarray(self.high)
        return lo + unit * (hi - lo)

    def salib_problem(self) -> dict:
        return {"num_vars": self.dimension, "names": list(self.names),
                "bounds": [[float(a), float(b)] for a, b in zip(self.low, self.high)]}


@dataclass(frozen=True)
class MonteCarloSampler:
    """``n_samples`` seeded uniform samples of ``space`` (see the module docstring)."""

    space: Space
    n_samples: int
    seed: int

    method = "montecarlo"

    @property
    def n_rows(self) -> int:
        return self.n_samples

    def _block(self, b: int) -> np.ndarray:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(self.seed, spawn_key=(b,))))
        return rng.random((SAMPLE_BLOCK, self.space.dimension))

    def rows(self, start: int, stop: int) -> np.ndarray:
        """Rows ``start .. stop - 1`` (parameter values, one column per parameter)."""
        if not 0 <= start <= stop <= self.n_rows:
            raise ValueError(f"rows {start}..{stop} outside 0..{self.n_rows}")
        if start == stop:
            return np.zeros((0, self.space.dimension))
        first, last = start // SAMPLE_BLOCK, (stop - 1) // SAMPLE_BLOCK
        unit = np.concatenate([self._block(b) for b in range(first, last + 1)])
        offset = first * SAMPLE_BLOCK
        return self.space.scale(unit[start - offset: stop - offset])

    def chunk_source(self, start: int, stop: int) -> "MonteCarloSampler":
        """What a worker needs for rows ``start .. stop - 1``: the sampler (it draws them)."""
        return self


class SaltelliSampler:
    """SALib's Saltelli/Sobol sample of ``space`` for first- and total-order indices:
    ``base_samples`` (a power of two) x (D + 2) rows."""

    method = "sobol"

    def __init__(self, space: Space, base_samples: int, seed: int) -> None:
        from SALib.sample import sobol as salib_sobol

        n = arg.integer("samples", base_samples, 2)
        if n & (n - 1):
            raise ValueError(f"samples = {n}: the Sobol method needs a power of two (e.g. {1 << (n.bit_length() - 1)} "
                             f"or {1 << n.bit_length()}), for the balance of the Sobol' sequence")
        self.space, self.base_samples, self.seed = space, n, seed
        self.matrix = salib_sobol.sample(space.salib_problem(), n, calc_second_order=False, scramble=True, seed=seed)

    @property
    def n_rows(self) -> int:
        return int(self.matrix.shape[0])

    def rows(self, start: int, stop: int) -> np.ndarray:
        return np.array(self.matrix[start:stop])

    def chunk_source(self, start: int, stop: int) -> "RowSlice":
        """What a worker needs for rows ``start .. stop - 1``: the rows themselves."""
        return RowSlice(start, self.rows(start, stop))


@dataclass(frozen=True)
class RowSlice:
    """Rows ``start ..`` of a stored sample, shipped to the worker that computes them."""

    start: int
    values: np.ndarray

    def rows(self, start: int, stop: int) -> np.ndarray:
        return self.values[start - self.start: stop - self.start]


def chunk_bounds(n_rows: int, chunk: int) -> List[tuple]:
    """``[(start, stop), ...]`` of consecutive chunks of at most ``chunk`` rows."""
    return [(s, min(s + chunk, n_rows)) for s in range(0, n_rows, chunk)]

