"""The reader's side of a result (a comparison, a calibration, a diagnosis, an improvement): a
mixin with ``summary()`` (the CLI's text), ``to_frame(table)`` (:mod:`.frames`),
``_repr_html_()`` (a notebook cell: :mod:`.views` without figures) and ``report(path)`` (the
self-contained HTML file: :mod:`.file`).

A class names its kind in ``REPORT_KIND``; the work is imported when called, so that the result
modules do not load jinja2, pandas or matplotlib on import.
"""

from __future__ import annotations

from typing import ClassVar, Optional

__all__ = ["ReaderViews"]


class ReaderViews:
    """Views of a result class with ``to_dict()`` and ``REPORT_KIND``."""

    REPORT_KIND: ClassVar[str]

    def summary(self) -> str:
        """The result as the CLI prints it (every size with its unit)."""
        from jetcore.report.views import text_of

        return text_of(self)

    def to_frame(self, table: Optional[str] = None):
        """A DataFrame of one of the result's tables (``None``: its main one; a wrong name says
        which there are): see :data:`jetcore.report.frames.TABLES`."""
        from jetcore.report.frames import frame

        return frame(self.REPORT_KIND, self.to_dict(), table)

    def _repr_html_(self) -> str:
        from jetcore.report.views import notebook_html

        return notebook_html(self)

    def report(self, path, title: Optional[str] = None) -> str:
        """Write the self-contained HTML report to ``path`` (figures inline, no network); returns
        the path written."""
        from jetcore.report.file import write

        return write(self, path, title)
