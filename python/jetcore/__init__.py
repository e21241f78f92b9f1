"""jetcore: fast, trustworthy simulation and model diagnosis for injector dynamics.

The numerical core (integrators, exact events, contact mechanics, the two injector models and
their parallel sweeps) is Rust, in ``jetcore._core``; this package adds the workflow around it.
"""

from jetcore._core import __version__

__all__ = ["__version__"]
