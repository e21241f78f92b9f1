"""Plain JSON values from jetcore's results: numpy scalars and arrays become numbers and lists,
tuples lists, NaN and infinity ``null`` (strict JSON has no NaN), anything else its ``str``."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np


def json_safe(obj: Any) -> Any:
    """``obj`` with every value a plain JSON type (see the module docstring)."""
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [json_safe(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)
