"""Writes a benchmark's results into its own section of benchmarks/README.md."""

from __future__ import annotations

from pathlib import Path

from mol_torchrl.reporting.sections import write_section as _write_section

README = Path(__file__).parent / "README.md"


def write_section(name: str, markdown: str, command: str | None = None) -> None:
    """Replace (or append) the section between ``<!-- name:start -->`` and ``<!-- name:end -->``."""
    _write_section(README, name, markdown, command)
