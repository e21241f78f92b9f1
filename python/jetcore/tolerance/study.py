"""A tolerance study from end to end: sample, run the chunks on a Dask scheduler, aggregate in a
streaming way, analyse (Sobol), report (a JSON-ready dict, the contract of ``jetcore tolerance
--json``). docs/tolerance.md describes the method."""

from __future__ import annotations

import sys
import time
from typing import Any, Dict, List, Mapping, Optional, Union

import numpy as np

from jetcore import arguments as arg
from jetcore.tolerance.aggregate import QUANTILE_LEVELS, QUANTILE_REL_RESOLUTION, StreamingStats
from jetcore.tolerance.engine import open_client, run_chunks, scheduler_name
from jetcore.tolerance.result import ToleranceStudy
from jetcore.tolerance.sampling import METHODS, MonteCarloSampler, SaltelliSampler, Space, chunk_bounds
from jetcore.tolerance.sobol import SobolOutputs
from jetcore.tolerance.spreads import spread_space

__all__ = ["tolerance_study", "run_study", "SAMPLE_ERRORS_LISTED"]

#: Distinct messages of failed samples a report lists (all are counted).
SAMPLE_ERRORS_LISTED = 5


def _none_if_nan(values) -> List[Optional[float]]:
    return [float(v) if np.isfinite(v) else None for v in values]


def _sampler(space: Space, samples: int, seed: int, method: str, n_outputs: int):
    if method == "montecarlo":
        return MonteCarloSampler(space, samples, seed)
    rows = samples * (space.dimension + 2)
    if rows * n_outputs > arg.MAX_SOBOL_VALUES:
        raise ValueError(f"a Sobol study of {samples} samples x {space.dimension + 2} rows x {n_outputs} outputs keeps "
                         f"{rows * n_outputs} values; at most {arg.MAX_SOBOL_VALUES} (fewer samples or outputs)")
    return SaltelliSampler(space, samples, seed)


def run_study(outputs, space: Space, samples: int, *, seed: int = 0, method: str = "montecarlo",
              scheduler: str = "threads", chunk: Optional[int] = None, workers: Optional[int] = None,
              progress: bool = False, fail_chunks: Optional[Mapping[int, int]] = None) -> Dict[str, Any]:
    """Run ``outputs`` (what a model kind's ``tolerance_outputs`` returns, or any object with
    ``axis``, ``quantity``, ``evaluate`` and ``chunk_hint``) over ``space``: ``samples`` Monte
    Carlo rows, or ``samples`` (a power of two) Sobol base samples, in chunks of ``chunk`` rows on
    ``scheduler``; a progress bar on stderr per chunk when ``progress``. The report: see
    :func:`tolerance_study`. ``fail_chunks`` is a test hook (chunk index -> attempts that fail)."""
    method = arg.choice("method", method, METHODS)
    samples = arg.integer("samples", samples, 1, arg.MAX_SAMPLES)
    seed = arg.integer("seed", seed, 0, 2 ** 63 - 1)
    scheduler = scheduler_name(scheduler)
    chunk = int(outputs.chunk_hint) if chunk is None else arg.integer("chunk", chunk, 1, arg.MAX_SAMPLES)
    if workers is not None:
        workers = arg.integer("workers", workers, 1, arg.MAX_WORKERS)
    axis_name, axis_values = outputs.axis
    n_out = len(axis_values)
    t0 = time.perf_counter()
    sampler = _sampler(space, samples, seed, method, n_out)
    nominal, _ = outputs.evaluate(np.asarray([space.nominal]))
    stats = StreamingStats(n_out, shift=nominal[0])
    kept = SobolOutputs(sampler, n_out) if method == "sobol" else None
    failed_samples = 0
    messages: Dict[str, int] = {}

    def on_result(start: int, values: np.ndarray, errors: List[Optional[str]]) -> None:
        nonlocal failed_samples
        stats.add(values)
        if kept is not None:
            kept.add(start, values)
        for e in errors:
            if e is not None:
                failed_samples += 1
                if len(messages) < SAMPLE_ERRORS_LISTED:
                    messages.setdefault(" ".join(e.split()), start)

    bounds = chunk_bounds(sampler.n_rows, chunk)
    from tqdm import tqdm

    with tqdm(total=len(bounds), desc="tolerance", unit="chunk", file=sys.stderr, disable=not progress,
              leave=False) as bar, open_client(scheduler, workers) as client:
        chunks = run_chunks(client, outputs, sampler, bounds, on_result, on_chunk=bar.update, fail_chunks=fail_chunks)
    out: Dict[str, Any] = {
        "method": method,
        "n_samples": sampler.n_rows,
        "seed": seed,
        "scheduler": scheduler,
        "chunk": chunk,
        "n_chunks": len(bounds),
        "parameters": {n: {"nominal": v, "low": a, "high": b}
                       for n, v, a, b in zip(space.names, space.nominal, space.low, space.high)},
        "quantity": outputs.quantity,
        axis_name: list(axis_values),
        "nominal": _none_if_nan(nominal[0]),
        "n_valid": [int(n) for n in stats.count],
        "mean": stats.mean(),
        "std": stats.std(),
        "min": _none_if_nan(stats.low),
        "max": _none_if_nan(stats.high),
        "quantiles": stats.quantiles(QUANTILE_LEVELS),
        "quantile_rel_resolution": QUANTILE_REL_RESOLUTION,
        "failed_samples": failed_samples,
        "sample_errors": list(messages),
        "failed_chunks": chunks["failed"],
        "retried_chunks": chunks["retried"],
    }
    if kept is not None:
        out["base_samples"] = samples
        out["sobol"] = kept.indices()
    out["seconds"] = time.perf_counter() - t0
    return out


def tolerance_study(model: Union[str, Any], spreads: Mapping[str, float], samples: int = 1000, *, seed: int = 0,
                    method: str = "montecarlo", scheduler: str = "threads", chunk: Optional[int] = None,
                    workers: Optional[int] = None, progress: bool = False,
                    fail_chunks: Optional[Mapping[int, int]] = None, **conditions: Any) -> ToleranceStudy:
    """A tolerance study of ``model`` (a model object, or a model name for its default set):
    each parameter of ``spreads`` (name -> REL) uniform over value x (1 - REL) .. value x
    (1 + REL), clipped to its allowed range; ``conditions`` are the model's study conditions
    (gas: ``pressure_bar``, ``from_ms``, ``to_ms``, ``step_ms``; jet: ``voltage``,
    ``duration_ms``).

    ``method``: "montecarlo" (``samples`` seeded uniform samples) or "sobol" (``samples`` base
    samples, a power of two, x (D + 2) rows of SALib's Saltelli sample, and first- and total-order
    Sobol' indices). ``scheduler``: "threads", "processes" (a local cluster of ``workers``
    processes) or "tcp://HOST:PORT"; ``chunk``: rows per task (default: the model's hint). The
    same seed gives bit-identical results for every scheduler and chunk size.

    Returns a :class:`jetcore.tolerance.result.ToleranceStudy`, a JSON-ready dict that also
    shows itself (``summary()``, ``to_frame()``, ``report(path)``): ``model``, ``method``,
    ``n_samples`` (rows run), ``seed``, ``parameters`` (name -> nominal, low, high, spread),
    ``conditions``, ``quantity``, the output
    axis (gas: ``injection_time_ms``; jet: ``quantity`` names), and per output ``nominal``,
    ``n_valid``, ``mean``, ``std``, ``min``, ``max``, ``quantiles`` ("0.01" ... "0.99" -> list);
    ``failed_samples`` with ``sample_errors``, ``failed_chunks`` and ``retried_chunks``; for
    Sobol ``base_samples`` and ``sobol`` (``first``, ``total`` and their ``_conf``: parameter
    -> list over the outputs); ``seconds``. A chunk failing twice raises
    :class:`jetcore.tolerance.ChunkFailed`."""
    from jetcore.models import registry

    kind = registry.kind(model) if isinstance(model, str) else registry.kind_of(model)
    base = kind.default_model() if isinstance(model, str) else model
    space = spread_space(kind, base, spreads)
    outputs = kind.tolerance_outputs(base, space.names, **conditions)
    out = {"model": kind.name, "conditions": {k: v for k, v in conditions.items() if v is not None}}
    out.update(run_study(outputs, space, samples, seed=seed, method=method, scheduler=scheduler, chunk=chunk,
                         workers=workers, progress=progress, fail_chunks=fail_chunks))
    for name, rel in spreads.items():
        out["parameters"][name]["spread"] = float(rel)
    return ToleranceStudy(out)
