"""Chunks on Dask (``dask.distributed``): a study's rows are cut into chunks, each chunk one task
that draws its rows and runs them through the model's outputs in one parallel core sweep.

Schedulers (:func:`open_client`):

- ``"threads"``: an in-process cluster (``processes=False``) with one worker; each chunk's sweep
  already runs on every core (rayon), the second thread prepares the next chunk meanwhile;
- ``"processes"``: a ``LocalCluster`` of ``workers`` worker processes, each sweeping on
  cores / workers threads (``RAYON_NUM_THREADS``), so that they do not oversubscribe the cores;
- ``"tcp://HOST:PORT"``: an existing scheduler (``dask scheduler``; its ``dask worker``
  processes need jetcore installed).

A chunk whose task raises is submitted once more and recorded in ``retried``; a chunk that
fails twice stops the study with :class:`ChunkFailed` (no partial result is reported: a study
that silently lost samples would understate its spread). At most a few chunks per worker are in
flight, so memory stays bounded whatever the number of chunks; results are handed to
``on_result`` in completion order (the aggregation does not depend on it).
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
from typing import Any, Callable, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple

import numpy as np

__all__ = ["ChunkFailed", "run_chunk", "run_chunks", "open_client", "SCHEDULERS", "scheduler_name"]

#: The named schedulers (or an address tcp://HOST:PORT).
SCHEDULERS = ("threads", "processes")
#: How long a tcp:// scheduler has to answer.
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^tcp://[A-Za-z0-9_.\-]+:\d{1,5}$")


class ChunkFailed(RuntimeError):
    """A chunk failed on its retry too."""


def scheduler_name(value: Any) -> str:
    """``"threads"``, ``"processes"`` or a ``tcp://HOST:PORT`` address (a ValueError otherwise)."""
    if not isinstance(value, str) or not (value in SCHEDULERS or _ADDRESS.match(value)):
        from jetcore.arguments import short

        raise ValueError(f"scheduler = {short(value)}: allowed: threads, processes or tcp://HOST:PORT")
    return value


def run_chunk(outputs, source, start: int, stop: int, index: int, attempt: int,
              fail_attempts: int = 0) -> Tuple[int, np.ndarray, List[Optional[str]]]:
    """One chunk on a worker: rows ``start .. stop - 1`` drawn from ``source`` and evaluated by
    ``outputs``; returns (start, outputs, per-row errors). ``fail_attempts`` is a test hook: the
    first ``fail_attempts`` attempts of this chunk raise."""
    if attempt < fail_attempts:
        raise RuntimeError(f"injected failure of chunk {index}, attempt {attempt + 1}")
    values, errors = outputs.evaluate(source.rows(start, stop))
    return start, values, errors


@contextlib.contextmanager
def open_client(scheduler: str, workers: Optional[int] = None) -> Iterator[Any]:
    """A ``distributed.Client`` for ``scheduler`` (see the module docstring), closed on exit."""
    from distributed import Client, LocalCluster

    scheduler = scheduler_name(scheduler)
    cores = os.cpu_count() or 1
    quiet = dict(dashboard_address=":0", silence_logs=logging.ERROR)  # ":0": any free port, no warning
    if scheduler == "threads":
        with Client(processes=False, n_workers=1, threads_per_worker=2, **quiet) as client:
            yield client
    elif scheduler == "processes":
        n = cores if workers is None else int(workers)
        env = {"RAYON_NUM_THREADS": str(max(1, cores // n))}
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, env=env, **quiet) as cluster, \
                Client(cluster) as client:
            yield client
    else:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as err:
            raise OSError(f"cannot connect to the Dask scheduler at {scheduler}: {' '.join(str(err).split())}") from None
        with client:
            yield client


def _workers_of(client) -> int:
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # pragma: no cover - an unusual scheduler: assume one
        return 1


def run_chunks(client, outputs, sampler, bounds: Sequence[Tuple[int, int]],
               on_result: Callable[[int, np.ndarray, List[Optional[str]]], None],
               on_chunk: Optional[Callable[[], None]] = None,
               fail_chunks: Optional[Mapping[int, int]] = None) -> Dict[str, list]:
    """Run every chunk ``bounds[i] = (start, stop)`` on ``client``; ``on_result(start, values,
    errors)`` for each, ``on_chunk()`` after each. Returns ``{"failed": [...], "retried": [...]}``:
    every failed attempt (chunk index, rows, attempt, error) and the chunks that ran on their retry;
    raises :class:`ChunkFailed` when a chunk fails twice. ``fail_chunks`` (chunk index ->
    attempts that fail) is the test hook of :func:`run_chunk`."""
    from distributed import as_completed

    fail = dict(fail_chunks or {})
    window = 2 * _workers_of(client) + 2
    pending = iter(range(len(bounds)))
    where: Dict[Any, Tuple[int, int]] = {}  # future -> (chunk index, attempt)
    failed: List[Dict[str, Any]] = []
    retried: List[int] = []

    def submit(i: int, attempt: int):
        start, stop = bounds[i]
        fut = client.submit(run_chunk, outputs, sampler.chunk_source(start, stop), start, stop, i, attempt,
                            fail.get(i, 0), pure=False)
        where[fut] = (i, attempt)
        return fut

    queue = as_completed([submit(i, 0) for _, i in zip(range(window), pending)])
    for fut in queue:
        i, attempt = where.pop(fut)
        start, stop = bounds[i]
        if fut.status == "error":
            exc = fut.exception()
            error = " ".join(str(exc).split()) or type(exc).__name__
            failed.append({"chunk": i, "rows": [start, stop], "attempt": attempt + 1, "error": error})
            fut.release()
            if attempt > 0:
                raise ChunkFailed(f"chunk {i} (rows {start}..{stop - 1}) failed twice: {error}")
            queue.add(submit(i, 1))
            continue
        on_result(*fut.result())
        fut.release()
        if attempt > 0:
            retried.append(i)
        if on_chunk is not None:
            on_chunk()
        nxt = next(pending, None)
        if nxt is not None:
            queue.add(submit(nxt, 0))
    return {"failed": failed, "retried": sorted(retried)}
