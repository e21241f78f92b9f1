"""Tolerance studies: the spread of a model's outputs over part-to-part variation of its
parameters (Monte Carlo), and which parameter causes how much of it (Sobol' indices, SALib), on
Dask when one machine is not enough. docs/tolerance.md describes the method.

- :mod:`.spreads`: ``NAME=REL`` -> the parameter ranges; :mod:`.sampling`: the seeded samples;
- :mod:`.engine`: chunks on a Dask scheduler (threads, local processes, a cluster), retries;
- :mod:`.aggregate`: order- and chunk-independent streaming statistics; :mod:`.sobol`: indices;
- :mod:`.study`: :func:`tolerance_study` and :func:`run_study`, the whole study and its report;
- :mod:`.result`: :class:`ToleranceStudy`, that report with its views (text, tables, HTML page).

>>> r = tolerance_study("gas", {"a_fo_m2": 0.05}, samples=64, to_ms=2.0, step_ms=0.5)  # doctest: +SKIP
"""

from jetcore.tolerance.engine import SCHEDULERS, ChunkFailed
from jetcore.tolerance.result import ToleranceStudy
from jetcore.tolerance.sampling import METHODS, Space
from jetcore.tolerance.spreads import parse_spread, spread_space
from jetcore.tolerance.study import run_study, tolerance_study

__all__ = ["tolerance_study", "ToleranceStudy", "run_study", "Space", "spread_space", "parse_spread", "ChunkFailed",
           "METHODS", "SCHEDULERS"]
