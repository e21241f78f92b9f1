"""Diagnosis of missing physics: where a fitted model fails, which effect (or which fixed
parameter) explains the misfit, and whether adding it brings the misfit down to the noise.

- :mod:`.statistics`: goodness of fit, structure tests, multiple-testing correction;
- :mod:`.regions`: residual analysis and the regions where the model fails;
- :mod:`.screen`: cheap looks at every candidate (score test, screen of sizes);
- :mod:`.selection`: refits, likelihood-ratio tests, the verdict;
- :mod:`.pipeline`: :func:`diagnose`;
- :mod:`.improve`: :func:`add_effect` (before / after per region).
"""

from jetcore.diagnose.improve import Improvement, add_effect
from jetcore.diagnose.pipeline import Diagnosis, diagnose
from jetcore.diagnose.statistics import ALPHA, holm, lag1_autocorrelation, runs_test

__all__ = ["diagnose", "add_effect", "Diagnosis", "Improvement", "ALPHA", "holm", "runs_test",
           "lag1_autocorrelation"]
