"""jetcore: fast, trustworthy simulation and model diagnosis for injector dynamics.

The numerical core (integrators, exact events, contact mechanics, the two injector models and
their parallel sweeps) is Rust, in ``jetcore._core``; this package adds the workflow around it:

- :mod:`jetcore.gas`, :mod:`jetcore.jet`: the two models (paper 001 and paper 000);
- :mod:`jetcore.oscillator`: the core's exact-solution test body (bouncing ball, ...);
- :mod:`jetcore.measurements`: the tidy bench-data table (load, validate, write);
- :mod:`jetcore.metrics`, :mod:`jetcore.problems`, :mod:`jetcore.calibrate`: compare and fit;
- :mod:`jetcore.effects`, :mod:`jetcore.diagnose`: which physical effect is missing;
- :mod:`jetcore.cli`: the ``jetcore`` command.
"""

from jetcore._core import __version__
from jetcore.gas import GasInjector
from jetcore.jet import JetInjector
from jetcore.measurements import Measurements, MeasurementError, load

__all__ = ["__version__", "GasInjector", "JetInjector", "Measurements", "MeasurementError", "load"]
