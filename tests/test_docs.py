"""The documentation site: ``mkdocs build --strict`` from the docstrings (mkdocstrings), with a page a
package, the README's composition example and the recipe's flags; a broken reference fails it."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def build(config: Path, site: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
                          cwd=config.parent, capture_output=True, text=True)


def test_the_docs_build_strictly_with_a_page_a_package_and_the_flags(tmp_path):
    pytest.importorskip("mkdocstrings", reason="the docs need the dev extra (mkdocs, mkdocstrings)")
    done = build(ROOT / "mkdocs.yml", tmp_path / "site")
    assert done.returncode == 0, done.stderr[-3000:]
    site = tmp_path / "site"
    for package, name in (("envs", "QuadrupedEnv"), ("task", "VelocityCommand"), ("curriculum", "NSGA2Curriculum"),
                          ("collectors", "CurriculumCollector"), ("ppo", "make_actor_critic"), ("run", "RunDir"),
                          ("reporting", "Metric"), ("viz", "RerunStream")):
        assert name in (site / "api" / package / "index.html").read_text(), (package, name)
    flags = (site / "flags" / "index.html").read_text()
    from mol_torchrl.run.config import flags as all_flags

    for name in all_flags():
        assert f"<code>--{name.replace('_', '-')}</code>" in flags, name
    assert "the paper&#39;s four command spaces" in flags or "the paper's four command spaces" in flags
    assert "FastResetEnv" in (site / "composition" / "index.html").read_text()  # the README's example


def test_a_broken_reference_fails_the_build(tmp_path):
    pytest.importorskip("mkdocstrings", reason="the docs need the dev extra (mkdocs, mkdocstrings)")
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# Broken\n\n::: mol_torchrl.no_such_module\n")
    (tmp_path / "mkdocs.yml").write_text("site_name: broken\nplugins:\n  - mkdocstrings\n")
    done = build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert done.returncode != 0 and "mol_torchrl.no_such_module" in done.stderr, done.stderr[-2000:]
