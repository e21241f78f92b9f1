"""Fitting a model to measurements: the parameter type (:mod:`.parameters`), the model + data
problem (:mod:`.problem`), the engine (:mod:`.engine`: scipy least squares or Nelder-Mead,
finite-difference Jacobians in one parallel model call, uncertainties), agreement metrics
(:mod:`.metrics`), comparisons (:mod:`.compare`) and calibration reports (:mod:`.calibrate`).

The names below load their module on first use (``from jetcore.fit import calibrate_model``), so
that importing a model, which needs only :mod:`.parameters`, does not import scipy or pandas.
"""

import importlib

_EXPORTS = {
    "Parameter": "jetcore.fit.parameters", "FreeParameter": "jetcore.fit.parameters",
    "fit": "jetcore.fit.engine", "FitResult": "jetcore.fit.engine",
    "breakdown": "jetcore.fit.metrics", "Comparison": "jetcore.fit.compare",
    "calibrate_model": "jetcore.fit.calibrate", "CalibrationReport": "jetcore.fit.calibrate",
    "free_parameters": "jetcore.fit.calibrate", "parse_free": "jetcore.fit.calibrate",
}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'jetcore.fit' has no attribute {name!r}")
