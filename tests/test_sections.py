"""A generated section is headed by the command that wrote it, quoted so that pasting it reruns it."""

import shlex
import sys

from mol_torchrl.reporting.sections import write_section


def test_a_section_is_headed_by_its_command_line_quoted_as_typed(tmp_path, monkeypatch):
    argv = ["benchmarks/learning.py", "--extra", "--advantage nstep", "--runs", "nsga2:0"]
    monkeypatch.setattr(sys, "argv", argv)
    readme = tmp_path / "README.md"
    write_section(readme, "probe", "| a |")
    heading = readme.read_text().split("Measured with `", 1)[1].split("`", 1)[0]
    assert shlex.split(heading) == ["python", *argv]  # "--advantage nstep" stays one argument
    write_section(readme, "probe", "| b |")  # rewritten in place, not appended
    assert readme.read_text().count("<!-- probe:start -->") == 1 and "| b |" in readme.read_text()
