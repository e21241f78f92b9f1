"""Independent pure-Python reference implementations (scipy ``solve_ivp``) of both base models.

``reference.gas``: gas injector, paper 001 (spec/gas-injector.md).
``reference.jet``: needle-free jet injector, paper 000 (spec/jet-injector.md).

They import nothing from ``jetcore``: they are written from the papers and the spec only and
serve as the cross-check in the tests and as the named baseline in ``benchmarks/``. Import them
with ``tests/`` on ``sys.path`` (``from reference import gas, jet``); the benchmark scripts
``benchmarks/reference_gas.py`` and ``benchmarks/reference_jet.py`` do exactly that.
"""

from . import gas, jet

__all__ = ["gas", "jet"]
