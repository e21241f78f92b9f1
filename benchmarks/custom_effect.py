"""Overhead of a user-defined effect (an expression evaluated inside the Rust integrator)
against the same term built in (issue 6, part 2). Prints medians and the ratio.

    python benchmarks/custom_effect.py

Pairs with identical physics, so the predictions must agree too:
- jet: built-in ``orifice_discharge`` (Q = (1 - l) A_o v_jet) vs ``flow_area_factor: 1 - c``;
- gas: built-in ``gap_dependent_force`` (F_em (1 + g X)) vs ``needle_force: g * F_em * X``.
"""

import statistics
import time

import numpy as np

from jetcore import effects as fx
from jetcore.data.bundled import hidden_effect_table
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.models.gas.problem import GasProblem
from jetcore.models.jet.problem import JetProblem


def median_time(f, repeat=7):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def pair(name, built_in, custom, names_b, names_c, values, sets=16):
    th_b = np.repeat(np.array([values])[None, 0], sets, axis=0)
    th_c = th_b.copy()
    pb = built_in.predict(names_b, th_b)
    pc = custom.predict(names_c, th_c)
    agree = float(np.max(np.abs(pb - pc)))
    tb = median_time(lambda: built_in.predict(names_b, th_b))
    tc = median_time(lambda: custom.predict(names_c, th_c))
    print(f"{name:<44} built-in {1e3 * tb:8.2f} ms   user-defined {1e3 * tc:8.2f} ms   "
          f"ratio {tc / tb:5.2f}   max |difference| {agree:.2e}")


def main():
    print(f"baseline: the same term built into the Rust model; {16} parameter sets per call, parallel")
    jet_data = hidden_effect_table("jet_injector", {}, seed=0)
    user = fx.custom_effect("jet_injector", "my_discharge", "flow_area_factor", "1 - c",
                            {"c": {"null": 0.0, "lower": 0.0, "upper": 0.5}})
    pair("jet: discharge loss 0.1 (100 samples/shot)", JetProblem(JetInjector.default(), jet_data),
         JetProblem(JetInjector.default(), jet_data, custom=[user]), ["discharge_loss"], ["c"], [0.1])
    gas_data = hidden_effect_table("gas_injector", {}, seed=0, pressures_bar=(9.0,))
    user = fx.custom_effect("gas_injector", "my_gap_force", "needle_force", "g * F_em * X",
                            {"g": {"null": 0.0, "lower": 0.0, "upper": 10.0}})
    pair("gas: gap force gain 0.2 (101-point chart)", GasProblem(GasInjector.paper(), gas_data),
         GasProblem(GasInjector.paper(), gas_data, custom=[user]), ["gap_force_gain"], ["g"], [0.2])


if __name__ == "__main__":
    main()
