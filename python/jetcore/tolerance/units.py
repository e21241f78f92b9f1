"""The unit of a tolerance study's output, from its name (output names carry their units:
``injected_mass_mg``, ``peak_jet_speed_m_s``, ``delivered_volume_uL``)."""

from __future__ import annotations

__all__ = ["output_unit", "UNIT_SUFFIXES"]

#: Name suffix -> unit.
UNIT_SUFFIXES = (("_m_s", "m/s"), ("_uL", "uL"), ("_mg", "mg"))


def output_unit(name: str) -> str:
    return next((unit for suffix, unit in UNIT_SUFFIXES if name.endswith(suffix)), "")
