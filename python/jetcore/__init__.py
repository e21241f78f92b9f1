"""jetcore: fast, trustworthy simulation and model diagnosis for injector dynamics.

The numerical core (integrators, exact events, contact mechanics, the two injector models and
their parallel sweeps) is Rust, in ``jetcore._core``; this package adds the workflow around it:

- :mod:`jetcore.models`: the models (gas injector of paper 001, jet injector of paper 000, the
  core's test body), each with its registry entry, and the effect types;
- :mod:`jetcore.data`: measurement tables (format, validation, synthetic and bundled data);
- :mod:`jetcore.fit`: parameters, problems, the fit engine, metrics, comparison, calibration;
- :mod:`jetcore.diagnose`: where a model fails, which effect is missing, add it;
- :mod:`jetcore.viz`: figures; :mod:`jetcore.cli`: the ``jetcore`` command.

The names below load their module on first use, so that ``import jetcore`` is quick and loads
neither pandas, scipy nor matplotlib. Documentation: docs/ in the repository.
"""

import importlib

from jetcore._core import __version__

_EXPORTS = {
    "GasInjector": "jetcore.models.gas",
    "JetInjector": "jetcore.models.jet",
    "Measurements": "jetcore.data",
    "MeasurementError": "jetcore.data",
    "load": "jetcore.data",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'jetcore' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_EXPORTS))
