"""Generated sections of a markdown file: each between ``<!-- name:start -->`` and
``<!-- name:end -->``, headed by the command that wrote it, replaced whole when rewritten."""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path


def write_section(readme: str | Path, name: str, markdown: str, command: str | None = None) -> None:
    """Replace (or append) the section ``name`` of ``readme`` with ``markdown``, headed by
    ``command`` (by default this process's command line, quoted so that it can be pasted back)."""
    readme = Path(readme)
    command = command or "python " + shlex.join(sys.argv)
    body = f"<!-- {name}:start -->\nMeasured with `{command}`.\n\n{markdown.strip()}\n<!-- {name}:end -->"
    text = readme.read_text() if readme.exists() else "# Benchmarks\n"
    pattern = re.compile(rf"<!-- {re.escape(name)}:start -->.*?<!-- {re.escape(name)}:end -->", re.S)
    text = pattern.sub(lambda _: body, text) if pattern.search(text) else text.rstrip() + "\n\n" + body + "\n"
    readme.write_text(text)
