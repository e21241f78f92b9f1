"""Shared test setup: ``tests/`` on ``sys.path`` so that every test can import the independent
reference models (``from reference import gas, jet``) and the fuzz strategies (``from
fuzz.strategies import ...``), and the hypothesis profiles (``ci``, the default: quick and
seeded; ``long``: ten times the examples, new ones every run, with ``--hypothesis-profile=long``
or ``JETCORE_HYPOTHESIS_PROFILE=long``)."""

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

settings.register_profile("ci", derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("JETCORE_HYPOTHESIS_PROFILE", "ci"))
