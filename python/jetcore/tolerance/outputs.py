"""A tolerance study's outputs as its report names them: the key of the output axis (the gas
chart's ``injection_time_ms``, or the jet's output ``quantity`` names) and the unit each output
name carries (``injected_mass_mg``, ``peak_jet_speed_m_s``, ``delivered_volume_uL``). The text,
the tables and the figure of a study all read them here."""

from __future__ import annotations

from typing import Mapping

__all__ = ["AXIS_KEYS", "axis_key", "output_unit", "output_label"]

#: The report keys that may hold the output axis, in the order looked for (a gas report also has
#: a ``quantity``: the name of its one output).
AXIS_KEYS = ("injection_time_ms", "quantity")


def axis_key(report: Mapping) -> str:
    return next(k for k in AXIS_KEYS if k in report)


def _split(name: str) -> tuple:
    """(words, unit) of an output name: the last word is the unit, ``_m_s`` is m/s."""
    if name.endswith("_m_s"):
        return name[:-4], "m/s"
    head, _, unit = name.rpartition("_")
    return (head, unit) if head else (name, "")


def output_unit(name: str) -> str:
    """'peak_jet_speed_m_s' -> 'm/s', 'injected_mass_mg' -> 'mg'."""
    return _split(name)[1]


def output_label(name: str) -> str:
    """'injected_mass_mg' -> 'injected mass [mg]' (the name itself when it carries no unit)."""
    words, unit = _split(name)
    return f"{words.replace('_', ' ')} [{unit}]" if unit else name
