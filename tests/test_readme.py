"""The README's Python examples run as written (the composing example at one rollout, not 60)."""

import re
from pathlib import Path

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_the_composing_examples_run():
    composing = [b for b in BLOCKS if "CurriculumCollector(" in b or "FixedCommands(" in b or "gymnasium.make" in b]
    assert len(composing) == 3, [b[:60] for b in BLOCKS]
    namespace: dict = {}
    for block in composing:
        assert "total_rollouts=60" in block or "CurriculumCollector(" not in block
        exec(compile(block.replace("total_rollouts=60", "total_rollouts=1"), "README.md", "exec"), namespace)
    assert namespace["td"]["command"].shape == (3, 100, 3)
    assert (namespace["td"]["command"][:, -1] == namespace["td"]["command"][:, 0]).all()  # each env's own
    assert namespace["obs"].shape == (48,)


def test_every_relative_link_of_the_documents_resolves():
    """README.md, docs/ and benchmarks/README.md: each relative link (a file, a figure) exists,
    so that moving a reading or a figure cannot leave a dead link behind."""
    root = Path(__file__).resolve().parents[1]
    documents = [root / "README.md", root / "benchmarks" / "README.md", *sorted((root / "docs").glob("*.md"))]
    dead = []
    for document in documents:
        for target in re.findall(r"\]\(([^)\s]+)\)", document.read_text()):
            if "://" in target or target.startswith("#"):
                continue
            if not (document.parent / target.split("#")[0]).exists():
                dead.append(f"{document.relative_to(root)}: {target}")
    assert len(documents) >= 8 and dead == []
