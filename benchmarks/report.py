"""Writes a benchmark's results into its own section of benchmarks/README.md."""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).parent / "README.md"


def write_section(name: str, markdown: str, command: str | None = None) -> None:
    """Replace (or append) the section between ``<!-- name:start -->`` and ``<!-- name:end -->``."""
    command = command or "python " + " ".join(sys.argv)
    body = f"<!-- {name}:start -->\nMeasured with `{command}`.\n\n{markdown.strip()}\n<!-- {name}:end -->"
    text = README.read_text() if README.exists() else "# Benchmarks\n"
    pattern = re.compile(rf"<!-- {re.escape(name)}:start -->.*?<!-- {re.escape(name)}:end -->", re.S)
    text = pattern.sub(lambda _: body, text) if pattern.search(text) else text.rstrip() + "\n\n" + body + "\n"
    README.write_text(text)
