"""Fits and diagnoses run with one BLAS thread (jetcore.fit.blas), restored afterwards."""

import os

from threadpoolctl import threadpool_info, threadpool_limits

from jetcore.fit.blas import one_blas_thread


def blas_threads() -> dict:
    return {lib["filepath"]: lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


def test_one_blas_thread_inside_every_loaded_blas_and_restored_after():
    import scipy.optimize  # noqa: F401  (its BLAS loaded, so that the outer limit of 2 reaches it)

    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        inside = one_blas_thread(blas_threads)()
        after = blas_threads()
    # scipy's own BLAS is loaded by the wrapper before the limit, so the limit reaches it too.
    assert any("scipy" in path for path in inside), inside
    if (os.cpu_count() or 1) > 1:  # OpenBLAS caps its threads at the cores it found
        assert set(before.values()) == {2}, before
    assert set(inside.values()) == {1}, inside
    assert after == before


def test_the_limit_is_restored_when_the_call_raises():
    before = blas_threads()

    @one_blas_thread
    def fails():
        raise ValueError("bad input")

    try:
        fails()
    except ValueError:
        pass
    assert blas_threads() == before
