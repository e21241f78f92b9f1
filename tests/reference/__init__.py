"""Independent pure-Python reference implementations (scipy ``solve_ivp``) of both models, with
every effect of the effect catalogue, and bench-like measurement tables made from them.

``reference.gas``: gas injector, paper 001 (dimensionless eqs. 9-17, closed-seat hold), plus the
seven gas effects (lift_saturated_flow, eddy_current_lag, supply_droop, current_decay,
gap_dependent_force, asymmetric_restitution, rail_pressure_drop) and the paper's eqs. 18-21
(``derived_plus``, ``with_fitted_minus``).
``reference.jet``: needle-free jet injector, paper 000 (eqs. 1-8, regularised friction), plus
the six jet effects (semi_inductance, nonlinear_tip_stiffness, bl_variation, orifice_discharge,
orifice_distension, eddy_current_lag).
``reference.tables``: ``gas_chart_table`` and ``jet_trace_table``, pandas DataFrames in
jetcore's tidy measurement format with seeded Gaussian noise.

Every effect is off at its null value 0, and then the results are the base model's bit for bit.
They import nothing from ``jetcore``: the base models are written from the papers and the
project's reading of them, the effects from the effect catalogue's definitions. They serve as the
cross-check in the tests, as the named baseline in ``benchmarks/``, and as a data source for
benchmarks that must not rely on data made by jetcore's own code. Import them with ``tests/`` on
``sys.path`` (``from reference import gas, jet, tables``); the benchmark scripts
``benchmarks/reference_gas.py`` and ``benchmarks/reference_jet.py`` do exactly that.
"""

from . import gas, jet, tables

__all__ = ["gas", "jet", "tables"]
