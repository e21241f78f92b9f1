"""Measurement tables: the tidy CSV format and its rules (:mod:`.schema`, :mod:`.validate`,
:mod:`.csv_io`), the validated table (:mod:`.table`), synthetic tables predicted by a model plus
seeded noise (:mod:`.synthetic`), and the bundled datasets (:mod:`.bundled`). The format is
documented in docs/measurements.md."""

from jetcore.data.schema import DefaultConditionWarning, MeasurementError
from jetcore.data.table import Measurements, Trace, load

__all__ = ["Measurements", "MeasurementError", "DefaultConditionWarning", "Trace", "load"]
