"""A tolerance study's result: the JSON-ready dict of :func:`jetcore.tolerance.tolerance_study`
(its keys are the contract of ``jetcore tolerance --json``), with the reader's views of every
other result: ``summary()`` (the CLI's text), ``to_frame("outputs" | "parameters" | "sobol")``,
a notebook view and ``report(path)``, the self-contained HTML page (docs/reports.md)."""

from __future__ import annotations

from typing import ClassVar

from jetcore.report.reader import ReaderViews

__all__ = ["ToleranceStudy"]


class ToleranceStudy(dict, ReaderViews):
    """The report of a tolerance study: a dict (see :func:`jetcore.tolerance.tolerance_study`)
    that also shows itself."""

    REPORT_KIND: ClassVar[str] = "tolerance"

    def to_dict(self) -> dict:
        return dict(self)
