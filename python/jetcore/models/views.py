"""The reader's views of a model (a notebook's ``_repr_html_``, ``summary()`` as text,
``to_frame()``), from one table the model gives of itself (``parameter_table()``: one dict per
parameter with ``name``, ``symbol``, ``value``, ``unit``, ``default``, ``range``, ``effect``,
``description``).

A mixin of the model classes; it renders through :mod:`jetcore.report.render`, which imports
nothing of jetcore, so a model's view needs neither its kind nor the registry (an import cycle).
"""

from __future__ import annotations

__all__ = ["ModelViews", "value_text"]


def value_text(x, unit: str = "") -> str:
    """A value in 6 significant digits with its unit (a dimensionless "1" left out)."""
    text = f"{x:.6g}"
    return text if unit in ("", "1", None) else f"{text} {unit}"


class ModelViews:
    """``summary()``, ``to_frame()`` and ``_repr_html_()`` for a class with ``KIND``,
    ``active_effects()`` and ``parameter_table()``."""

    def _title(self) -> str:
        effects = self.active_effects()
        return f"{self.KIND}, effects: {', '.join(effects) if effects else 'none'}"

    def summary(self) -> str:
        """Every parameter with its value and unit; '*' marks a value off its default."""
        rows = self.parameter_table()
        width = max(len(r["name"]) for r in rows)
        lines = [self._title()]
        for r in rows:
            changed = "*" if r["value"] != r["default"] else " "
            where = f"  [{r['effect']}]" if r["effect"] else ""
            lines.append(f"  {r['name']:<{width}} {changed} {value_text(r['value'], r['unit'])}{where}")
        lines.append("  (* differs from the default)")
        return "\n".join(lines)

    def to_frame(self):
        """A DataFrame of :meth:`parameter_table`, one row per parameter (index: the name)."""
        import pandas as pd

        return pd.DataFrame(self.parameter_table()).set_index("name")

    def _repr_html_(self) -> str:
        from jetcore.report.render import fragment

        rows = [[r["name"], r["symbol"],
                 {"text": f"{r['value']:.6g}", "flag": None if r["value"] == r["default"] else "off the default"},
                 r["unit"], f"{r['default']:.6g}", r["range"], r["effect"] or "", r["description"]]
                for r in self.parameter_table()]
        table = {"caption": "parameters (marked !: off the default)",
                 "columns": ["name", "symbol", "value", "unit", "default", "allowed", "effect", "meaning"],
                 "numeric": [False, False, True, False, True, False, False, False],
                 "prose": [False] * 7 + [True], "rows": rows}
        section = {"id": "parameters", "title": "Parameters", "paragraphs": [], "tables": [table], "figures": []}
        return fragment(self._title(), None, [section])
