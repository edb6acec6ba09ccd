"""CHANGELOG.md keeps Keep a Changelog's form, cites commits that exist, and gives every breaking
change a migration line."""

import re
import subprocess
from pathlib import Path

import pytest

import mol_torchrl

ROOT = Path(__file__).resolve().parents[1]
CHANGELOG = (ROOT / "CHANGELOG.md").read_text()
KINDS = ("Added", "Changed", "Deprecated", "Removed", "Fixed", "Security")  # Keep a Changelog's order


def releases() -> dict[str, dict[str, list[str]]]:
    """{release heading: {change kind: [bullet, ...]}}, a bullet with its continuation lines."""
    out: dict[str, dict[str, list[str]]] = {}
    release = kind = None
    for line in CHANGELOG.splitlines():
        if line.startswith("## ["):
            release, kind = line[4:], None
            out[release] = {}
        elif line.startswith("### ") and release is not None:
            kind = line[4:].split(" (")[0]
            out[release][kind] = []
        elif kind is not None and line.startswith("- "):
            out[release][kind].append(line[2:])
        elif kind is not None and line.startswith("  ") and out[release][kind]:
            out[release][kind][-1] += " " + line.strip()
    return out


def test_releases_are_unreleased_then_the_packages_version_with_keep_a_changelog_kinds_in_order():
    found = releases()
    names = list(found)
    assert names[0] == "Unreleased]"
    assert names[1].startswith(f"{mol_torchrl.__version__}] - "), names[1]
    assert re.fullmatch(r"\d+\.\d+\.\d+\] - \d{4}-\d{2}-\d{2}", names[1])
    for release, kinds in found.items():
        assert set(kinds) <= set(KINDS), (release, kinds.keys())
        assert list(kinds) == [k for k in KINDS if k in kinds], (release, list(kinds))
        assert all(kinds.values()), f"{release}: an empty section"


def test_every_breaking_change_has_its_migration_line():
    breaking = [(r, b) for r, kinds in releases().items() for k in ("Changed", "Removed")
                for b in kinds.get(k, [])]
    assert len(breaking) >= 10
    missing = [f"{r}: {b[:80]}" for r, b in breaking if "Migration:" not in b]
    assert not missing, missing


def test_every_cited_commit_is_in_this_repositorys_history():
    cited = sorted(set(re.findall(r"\b[0-9a-f]{7}\b", CHANGELOG)))
    assert len(cited) >= 30
    git = ["git", "-C", str(ROOT)]
    if subprocess.run([*git, "rev-parse", "--git-dir"], capture_output=True).returncode != 0:
        pytest.skip("not a git checkout (an sdist): the citations cannot be looked up")
    shallow = subprocess.run([*git, "rev-parse", "--is-shallow-repository"], capture_output=True, text=True)
    if shallow.stdout.strip() == "true":
        pytest.skip("a shallow clone holds only the newest commits")
    unknown = [c for c in cited
               if subprocess.run([*git, "cat-file", "-e", f"{c}^{{commit}}"], capture_output=True).returncode]
    assert not unknown, f"cited in CHANGELOG.md but not commits here: {unknown}"
