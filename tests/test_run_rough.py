"""benchmarks/run_rough.sh starts the rough-terrain queue only from a clean worktree at the frozen
commit its protocol names, and then runs that worktree's compare.py on the rough preset, with its
package first on PYTHONPATH (a stand-in Python records the call)."""

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "run_rough.sh"
GIT = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]


def run(frozen: Path, main: Path, python: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT), str(frozen), str(main)], capture_output=True, text=True,
                          env={**os.environ, "PYTHON": str(python)})


def test_the_rough_queue_starts_only_at_the_named_frozen_commit_unchanged(tmp_path):
    frozen, main = tmp_path / "frozen", tmp_path / "main"
    (frozen / "recipes").mkdir(parents=True)
    (frozen / "recipes" / "compare.py").write_text("# the frozen commit's\n")
    subprocess.run([*GIT, "init", "-q"], cwd=frozen, check=True)
    subprocess.run([*GIT, "add", "."], cwd=frozen, check=True)
    subprocess.run([*GIT, "commit", "-qm", "frozen"], cwd=frozen, check=True)
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=frozen, capture_output=True, text=True).stdout.strip()
    python = tmp_path / "python"  # records its arguments and PYTHONPATH
    python.write_text(f'#!/bin/sh\necho "$(pwd) $PYTHONPATH $*" > {tmp_path / "called"}\n')
    python.chmod(0o755)
    protocol = main / "benchmarks" / "protocol_rough.md"
    protocol.parent.mkdir(parents=True)

    protocol.write_text("# Protocol\n\nNamed here, in one line of the form ``- Frozen commit: `SHA` ``.\n")
    done = run(frozen, main, python)
    assert done.returncode == 1 and "names no frozen commit yet" in done.stderr
    protocol.write_text(protocol.read_text() + f"- Frozen commit: `{'a' * 40}` (named 2026-12-21)\n")
    done = run(frozen, main, python)
    assert done.returncode == 1 and f"is at {head}, not the frozen commit {'a' * 40}" in done.stderr
    two = protocol.read_text() + f"- Frozen commit: `{'b' * 40}` (named again)\n"
    protocol.write_text(two)
    done = run(frozen, main, python)
    assert done.returncode == 1 and "names more than one frozen commit" in done.stderr
    protocol.write_text(two.replace(f"- Frozen commit: `{'b' * 40}` (named again)\n", "").replace("a" * 40, head))
    (frozen / "recipes" / "compare.py").write_text("# changed\n")
    done = run(frozen, main, python)
    assert done.returncode == 1 and "has changes to tracked files" in done.stderr
    assert not (tmp_path / "called").exists()
    subprocess.run(["git", "checkout", "-q", "--", "."], cwd=frozen, check=True)
    done = run(frozen, main, python)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "called").read_text().split() == [  # in the frozen worktree, its package first
        str(frozen), str(frozen), "recipes/compare.py", "--preset", "rough",
        "--out", f"{main}/benchmarks/results/rough", "--no-section"]
