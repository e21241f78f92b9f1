"""Bench-like truths for testing a diagnosis: the reference models' parameters a few percent
off their defaults, with one hidden effect (or none), as a table of measurements.

A case is a plain dict (JSON-safe): ``model`` ("gas_injector" / "jet_injector"), ``seed``,
``base`` ({jetcore parameter name: relative deviation}), ``effect`` (a catalogue name or None)
and ``effect_params`` ({reference field: value}). The names are jetcore's (the caller draws them
from jetcore's default free set and its fixed parameters); the maps below translate them into
the reference's fields, so this module, like the references, imports nothing from ``jetcore``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Optional, Sequence

import numpy as np
import pandas as pd

from . import gas, jet, tables

__all__ = ["GAS_MAP", "GAS_FITTED_MINUS", "JET_MAP", "GAS_TIMES_MS", "JET_TIMES_MS", "draw_case",
           "reference_params", "case_table"]

#: jetcore gas parameter -> (reference field, a dotted path into GasParams, and the factor from
#: jetcore's value to the reference's).
GAS_MAP = {
    "zeta": ("zeta", 1.0), "g3": ("g3", 1.0), "g4": ("g4", 1.0), "xi": ("xi", 1.0), "g5": ("g5", 1.0),
    "a_fo_m2": ("a_fo_mm2", 1e6), "omega_n_rad_s": ("f_n_Hz", 1.0 / (2.0 * math.pi)),
    "release_i0sq_a2": ("release_a_A2", 1.0), "release_i0sq_per_bar_a2": ("release_b_A2_per_bar", 1.0),
    "theta_plus": ("plus.theta", 1.0), "g1_plus": ("plus.g1", 1.0), "g2_plus": ("plus.g2", 1.0),
    "i_g": ("i_g_A", 13.0 / 5.40),
}
#: Set through eqs. 18-21 (the "+" set follows, scaled reading), not one by one.
GAS_FITTED_MINUS = ("g2_minus", "theta_minus", "l2_minus")
#: jetcore jet parameter -> JetParams field.
JET_MAP = {
    "coil_resistance_ohm": "R_ohm", "coil_inductance_H": "L_H", "force_constant_N_A": "Bl_N_per_A",
    "coil_mass_kg": "m_c_kg", "piston_mass_kg": "m_p_kg", "tip_stiffness_N_m": "K_p_N_per_m",
    "coil_damping_N_s_m": "D_C_Ns_per_m", "piston_damping_N_s_m": "D_P_Ns_per_m", "preload_force_N": "F_P_N",
    "coulomb_pressure_coeff_m2": "C_CFF_m2", "breakaway_ratio": "C_BF", "stribeck_coeff_s_m": "C_TA_s_per_m",
    "viscous_friction_N_s_m": "C_VF_Ns_per_m", "bulk_modulus_Pa": "B_af_Pa", "orifice_radius_m": "orifice_radius_m",
    "piston_area_m2": "A_p_m2", "fluid_length_m": "L_f_m", "density_kg_m3": "rho_kg_per_m3",
}
#: Bench layouts: gas charts at 8, 9, 10 bar every 0.05 ms (303 points, the bundled sets');
#: jet coil and piston traces of 25 ms steps at 200, 304 and 400 V, every 0.1 ms over 30 ms
#: (1806 samples).
GAS_TIMES_MS = tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10))
JET_TIMES_MS = tuple(np.round(np.arange(0.0, 30.0 + 1e-9, 0.1), 10))
JET_STEPS = ((200.0, 25.0), (304.0, 25.0), (400.0, 25.0))


def _set(params, path: str, value: float):
    if "." in path:
        branch, field = path.split(".")
        return dataclasses.replace(params, **{branch: dataclasses.replace(getattr(params, branch), **{field: value})})
    return dataclasses.replace(params, **{path: value})


def _get(params, path: str) -> float:
    obj = params
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)


def draw_case(model: str, seed: int, names: Sequence[str], spread: float, effect: Optional[str] = None,
              effect_params: Sequence[tuple] = (), size_range: tuple = (0.25, 2.0)) -> dict:
    """A seeded truth: each of ``names`` off by a uniform relative deviation in [-spread, spread];
    the effect's parameters ``effect_params`` (tuples (name, null, lower, upper, typical size))
    at a size log-uniform over ``size_range`` times typical, on a random side that its bounds
    allow. Names the reference cannot take (gas parameters whose default is 0) are skipped."""
    rng = np.random.default_rng([seed, sum(map(ord, model)), sum(map(ord, str(effect)))])
    known = set(GAS_MAP) | set(GAS_FITTED_MINUS) if model == "gas_injector" else set(JET_MAP)
    rel = {n: float(rng.uniform(-spread, spread)) for n in dict.fromkeys(names) if n in known}
    out = {"model": model, "seed": seed, "base": rel, "effect": effect, "effect_params": {}}
    for name, null, lower, upper, typical in effect_params:
        size = typical * math.exp(rng.uniform(math.log(size_range[0]), math.log(size_range[1])))
        sides = [s for s in (1.0, -1.0) if lower <= null + s * size <= upper]
        out["effect_params"][name] = null + sides[int(rng.integers(len(sides)))] * size
    return out


def reference_params(case: Mapping):
    """The reference model's parameters of a case."""
    base, effect_params = case["base"], case["effect_params"]
    if case["model"] == "gas_injector":
        p = gas.PAPER
        minus = [getattr(p.minus, k) * (1 + base.get(f"{k}_minus", 0.0)) for k in ("g2", "theta", "l2")]
        p = gas.with_fitted_minus(p, *minus, plus="scaled")
        for name, r in base.items():
            if name in GAS_MAP:
                path, _ = GAS_MAP[name]
                p = _set(p, path, _get(p, path) * (1 + r))
        return dataclasses.replace(p, **effect_params)
    p = jet.DEFAULT
    for name, r in base.items():
        p = _set(p, JET_MAP[name], _get(p, JET_MAP[name]) * (1 + r))
    return dataclasses.replace(p, **effect_params)


def case_table(case: Mapping, *, pressures_bar=(8.0, 9.0, 10.0), injection_times_ms=GAS_TIMES_MS,
               gas_std_mg: float = 0.05, steps=JET_STEPS, times_ms=JET_TIMES_MS, jet_std: float = 0.02,
               workers: int = 2) -> pd.DataFrame:
    """The measurement table of a case: the bench layouts above and the bundled sets' noise
    (0.05 mg; 0.02 mm) unless told. Jet steps are experiments ``test1, test2, ...`` in the order
    of ``steps`` ((voltage [V], duration [ms]) pairs), each with its own noise draw."""
    params = reference_params(case)
    if case["model"] == "gas_injector":
        return tables.gas_chart_table(params, pressures_bar=pressures_bar, injection_times_ms=injection_times_ms,
                                      std_mg=gas_std_mg, seed=case["seed"], max_workers=workers)
    frames = []
    for k, (volts, duration_ms) in enumerate(steps, 1):
        f = tables.jet_trace_table(params, step_voltage_V=volts, duration_ms=duration_ms, times_ms=times_ms,
                                   std=jet_std, seed=[case["seed"], k])
        frames.append(f.assign(experiment=f"test{k}"))
    return pd.concat(frames, ignore_index=True)
