"""ruff, as `make lint` runs it, passes on every tracked Python file: CI runs it through the suite."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "mol_torchrl", "recipes", "tests", "benchmarks"],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]


def test_nothing_edits_sys_path():
    """Scripts import the installed package, tests load scripts by their path (tests/scripts.py):
    no ``sys.path`` insert or append anywhere in the repository's Python."""
    edits = ("sys.path." + "insert(", "sys.path." + "append(")  # split: this file would match itself
    offenders = [f"{path.relative_to(ROOT)}:{k}" for folder in ("mol_torchrl", "recipes", "tests", "benchmarks")
                 for path in sorted((ROOT / folder).rglob("*.py"))
                 for k, line in enumerate(path.read_text().splitlines(), 1) if any(e in line for e in edits)]
    assert offenders == []
