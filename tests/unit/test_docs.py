"""The documentation says what the code does: every table marked as generated in docs/ is what
the listing command prints now (``python docs/update_tables.py`` rewrites them), and every model
has its tables."""

import importlib.util
from pathlib import Path

import pytest

from jetcore.arguments import MAX_TIME_MS
from jetcore.models import registry

DOCS = Path(__file__).resolve().parents[2] / "docs"
_spec = importlib.util.spec_from_file_location("update_tables", DOCS / "update_tables.py")
update_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(update_tables)


def generated_blocks():
    for page in sorted(DOCS.rglob("*.md")):
        for _, command, body, _ in update_tables.BLOCK.findall(page.read_text(encoding="utf-8")):
            yield str(page.relative_to(DOCS)), command, body


@pytest.mark.parametrize("page,command,body", list(generated_blocks()), ids=lambda v: str(v)[:40])
def test_generated_tables_are_current(page, command, body):
    assert body.strip() == update_tables.regenerate(command).strip(), (
        f"{page}: out of date; run python docs/update_tables.py")


def test_every_model_has_its_generated_tables():
    commands = {c for _, c, _ in generated_blocks()}
    for kind in registry.kinds():
        assert f"jetcore params {kind.short} --markdown" in commands
        assert f"jetcore effects {kind.short} --markdown" in commands


def test_the_allowed_values_of_measurement_tables_are_the_models():
    """docs/measurements.md lists every condition's and input's allowed values as the code has them."""
    text = (DOCS / "measurements.md").read_text(encoding="utf-8")
    for kind in registry.kinds():
        for name, c in kind.conditions.items():
            assert f"| {kind.name} | `{name}` | {c.allowed.text(c.unit)}" in text, name
        for name, q in kind.quantities.items():
            if q.is_input:
                assert f"| {kind.name} | `{name}` trace values | {q.allowed.text(q.unit)} |" in text, name
    assert f"| both | `time_ms` of a trace sample | [0, {MAX_TIME_MS:g}] ms" in text


def test_the_limits_in_numerics_are_the_codes():
    """docs/numerics.md's table of limits says what jetcore.arguments holds."""
    from jetcore import arguments as arg

    text = (DOCS / "numerics.md").read_text(encoding="utf-8")
    for limit in (arg.LIMITS["max_steps"], arg.LIMITS["prediction_max_steps"], f"{arg.MAX_TIME_MS:g} ms",
                  arg.MAX_POINTS, f"{arg.LIMITS['max_abs_voltage_V']:g} V", f"{arg.MAX_STARTS}; {arg.MAX_FIT_CALLS}",
                  arg.MAX_IMPACTS, f"{arg.MAX_SAMPLES}; {arg.MAX_WORKERS}", arg.MAX_SOBOL_VALUES):
        assert f"| {limit} |" in text, limit
