"""Rewrite every generated table of docs/ (the blocks between ``<!-- generated: COMMAND -->`` and
``<!-- end generated -->``) with what COMMAND prints now: ``python docs/update_tables.py``.
``tests/unit/test_docs.py`` fails when a block is out of date."""

import re
import shlex
import sys
from pathlib import Path

from jetcore.cli import listings

DOCS = Path(__file__).resolve().parent
BLOCK = re.compile(r"(<!-- generated: (.+?) -->\n)(.*?)(\n<!-- end generated -->)", re.S)


def regenerate(command: str) -> str:
    """The output of a listing COMMAND (``jetcore params gas --markdown``, ...)."""
    words = shlex.split(command)
    if words[:1] != ["jetcore"] or "--markdown" not in words:
        raise ValueError(f"not a generator command: {command!r}")
    if words[1] == "params":
        form = words[words.index("--form") + 1] if "--form" in words else "fit"
        return listings.parameters_markdown(words[2], form)
    if words[1] == "effects":
        return listings.effects_markdown(words[2])
    raise ValueError(f"unknown generator {command!r}")


def main() -> int:
    for page in sorted(DOCS.rglob("*.md")):
        text = page.read_text(encoding="utf-8")
        new = BLOCK.sub(lambda m: m.group(1) + regenerate(m.group(2)).strip() + m.group(4), text)
        if new != text:
            page.write_text(new, encoding="utf-8")
            print(f"updated {page.relative_to(DOCS.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
