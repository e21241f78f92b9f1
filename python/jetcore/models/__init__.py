"""The injector models: what every model provides (:mod:`jetcore.models.base`), the registry
of models (:mod:`jetcore.models.registry`), the effect types (:mod:`jetcore.models.effects`), and
one subpackage per model: :mod:`jetcore.models.gas` (paper 001's gas injector),
:mod:`jetcore.models.jet` (paper 000's needle-free jet injector), plus the core's exact-solution
test body (:mod:`jetcore.models.oscillator`).

This package file imports nothing, so that importing one model does not import the others.
"""
