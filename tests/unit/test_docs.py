"""The documentation says what the code does: every table marked as generated in docs/ is what
the listing command prints now, and every model parameter and effect is documented."""

import re
import shlex
from pathlib import Path

import pytest

from jetcore.cli import listings
from jetcore.models import registry

DOCS = Path(__file__).resolve().parents[2] / "docs"
BLOCK = re.compile(r"<!-- generated: (.+?) -->\n(.*?)\n<!-- end generated -->", re.S)


def generated_blocks():
    for page in sorted(DOCS.rglob("*.md")):
        for command, body in BLOCK.findall(page.read_text(encoding="utf-8")):
            yield page.relative_to(DOCS), command, body


def regenerate(command: str) -> str:
    words = shlex.split(command)
    assert words[:1] == ["jetcore"] and "--markdown" in words, command
    if words[1] == "params":
        form = words[words.index("--form") + 1] if "--form" in words else "fit"
        return listings.parameters_markdown(words[2], form)
    if words[1] == "effects":
        return listings.effects_markdown(words[2])
    raise AssertionError(f"unknown generator {command!r}")


@pytest.mark.parametrize("page,command,body", list(generated_blocks()), ids=lambda v: str(v)[:40])
def test_generated_tables_are_current(page, command, body):
    assert body.strip() == regenerate(command).strip(), f"{page}: run `{command}` and paste its output"


def test_every_model_has_its_generated_tables():
    commands = {c for _, c, _ in generated_blocks()}
    for kind in registry.kinds():
        assert f"jetcore params {kind.short} --markdown" in commands
        assert f"jetcore effects {kind.short} --markdown" in commands
