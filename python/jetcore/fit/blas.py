"""One linear-algebra thread while the model runs its own.

The fits' linear algebra (scipy's least squares takes an SVD of the Jacobian at every step) is
small: an (n_obs x n_free) matrix of a few thousand rows and a dozen columns. A threaded BLAS
(OpenBLAS, numpy's and scipy's default) splits it anyway and its threads spin while they wait,
beside the model's own worker threads and a diagnosis's parallel fits, on the same cores.
Measured (benchmarks/blas_threads.py: the robustness benchmark's jet case without an effect,
seed 1, 2 cores): the same 4122 model runs and verdict in 6.1 s with one BLAS thread against
10.4 s with OpenBLAS's default (1.69x). A gas diagnosis (303-point Jacobians) neither gains nor
loses (0.94x, within its run-to-run spread: its time is the model's).
threadpoolctl sets the limit for the duration of a call and restores it afterwards; it reaches
only libraries already loaded, so scipy's (its own OpenBLAS, loaded with scipy.optimize) is
loaded first: a fit's limit would otherwise miss it and a diagnosis's parallel fits would restore
each other's threads.
"""

from __future__ import annotations

import functools

__all__ = ["one_blas_thread"]


def one_blas_thread(f):
    """Run the decorated function with BLAS limited to one thread (then restored)."""
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        import scipy.optimize  # noqa: F401  (loads scipy's own BLAS: a limit covers loaded libraries only)
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return f(*args, **kwargs)
    return wrapper
