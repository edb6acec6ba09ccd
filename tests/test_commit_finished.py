"""benchmarks/commit_finished.sh, in a scratch repository with stand-ins for what it calls (the
package's ``finished`` and ``TOTAL``, compare.py's declared cells and reports, run_sensitivity.py):
each finished trial of the family and of the rough comparison is committed alone, then each
report with its count of the declared trials, even where a figure it names is not drawn yet (a
trial's parked checkpoint is removed in its commit, or after it); a
report whose code has uncommitted changes is held back while its trials are still committed."""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GIT = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]

STAND_INS = {
    "mol_torchrl/__init__.py": "",
    "mol_torchrl/reporting/__init__.py": "",
    "mol_torchrl/reporting/sensitivity.py": "TOTAL = 45_000\n",
    "mol_torchrl/trials.py": """
        import json
        from pathlib import Path


        def finished(trial, simulations):
            path = Path(trial) / "metrics.json"
            return path.is_file() and json.loads(path.read_text())["simulations"] >= simulations
        """,
    # the declared cells (3 family trials, 2 rough ones) and a report that counts the trials it finds
    "recipes/compare.py": """
        import re
        import sys
        from pathlib import Path

        FAMILY = [[("random", ["limited"], [0, 1]), ("nsga2", ["limited"], [0])]]
        ROUGH = [[("nsga3", ["rough"], [0, 1])]]


        def declared(stage):
            return {(method, scenario): seeds for method, scenarios, seeds in stage for scenario in scenarios}


        if __name__ == "__main__":
            name = sys.argv[sys.argv.index("--preset") + 1]
            out = Path("benchmarks/results") / name
            count = len(list(out.glob("trials/*/metrics.json")))
            (out / "report.md").write_text(f"{count} trials\\n")
            (out / f"{name}.md").write_text(f"{count} trials\\n")
            (out / "figures").mkdir(exist_ok=True)  # none drawn in it: an empty directory git cannot commit
            readme = Path("benchmarks/README.md")
            body = f"<!-- {name}:start -->\\n{count} trials\\n<!-- {name}:end -->"
            section = re.compile(rf"<!-- {name}:start -->.*?<!-- {name}:end -->", re.S)
            text = readme.read_text()
            appended = text.rstrip() + "\\n\\n" + body + "\\n"  # as reporting.write_section does
            readme.write_text(section.sub(body, text) if section.search(text) else appended)
        """,
    "benchmarks/run_sensitivity.py": """
        import sys
        from pathlib import Path

        if "--report-only" in sys.argv:  # no extension finished: no eval_curves.png
            Path("benchmarks/results/sensitivity/report.md").write_text("0 of 12 extensions\\n")
        """,
    "benchmarks/README.md": """
        # Benchmarks

        <!-- family:start -->
        nothing yet
        <!-- family:end -->

        <!-- sensitivity:start -->
        nothing yet
        <!-- sensitivity:end -->
        """,
    "benchmarks/results/sensitivity/report.md": "nothing yet\n",
    # the family trial's checkpoint, parked by an earlier session (benchmarks/park_trials.py)
    "benchmarks/results/parked/family/random-limited-seed0.tar.gz": "an archive\n",
    # an extension whose records were committed before its checkpoint was parked (the other order)
    "benchmarks/results/sensitivity/trials/random-run-seed1/metrics.json": '{"simulations": 45000}',
    "benchmarks/results/sensitivity/trials/random-run-seed1/config.json": '{"provenance": {"commit": "6c58a87c"}}',
    "benchmarks/results/parked/sensitivity/random-run-seed1.tar.gz": "an archive\n",
}


def finish(repo: Path, results: str, name: str, simulations: int = 20_000) -> None:
    trial = repo / "benchmarks" / "results" / results / "trials" / name
    trial.mkdir(parents=True)
    (trial / "metrics.json").write_text(f'{{"simulations": {simulations}}}')
    (trial / "config.json").write_text('{"provenance": {"commit": "6c58a87c6bd4"}}')


def log(repo: Path) -> list[str]:
    return subprocess.run(["git", "log", "--format=%s"], cwd=repo, capture_output=True, text=True).stdout.splitlines()


def committed(repo: Path, message: str) -> list[str]:
    """The paths the commit whose message starts with ``message`` changed."""
    sha = subprocess.run(["git", "log", "--format=%H", "--grep", f"^{message}"], cwd=repo, capture_output=True,
                         text=True).stdout.split()
    assert len(sha) == 1, (message, log(repo))
    return subprocess.run(["git", "show", "--name-only", "--format=", sha[0]], cwd=repo, capture_output=True,
                          text=True).stdout.split()


def wait_for(condition, committer: subprocess.Popen, output: Path, timeout: float = 60) -> None:
    deadline = time.time() + timeout
    while not condition():
        assert committer.poll() is None, output.read_text()
        assert time.time() < deadline, f"the committer did not get there: {output.read_text()}"
        time.sleep(0.2)


def test_finished_trials_and_their_reports_are_committed_and_a_report_is_held_back_during_code_changes(tmp_path):
    repo = tmp_path / "repo"
    for path, text in STAND_INS.items():
        (repo / path).parent.mkdir(parents=True, exist_ok=True)
        (repo / path).write_text(textwrap.dedent(text).lstrip())
    shutil.copy(ROOT / "benchmarks" / "commit_finished.sh", repo / "benchmarks")
    subprocess.run([*GIT, "init", "-q"], cwd=repo, check=True)
    subprocess.run([*GIT, "add", "."], cwd=repo, check=True)
    subprocess.run([*GIT, "commit", "-qm", "start"], cwd=repo, check=True)
    finish(repo, "family", "random-limited-seed0")
    finish(repo, "rough", "nsga3-rough-seed0")
    finish(repo, "sensitivity", "random-run-seed0")  # a copy not extended yet: not committed
    env = {**os.environ, "PYTHON": sys.executable, "PYTHONPATH": str(repo), "EVERY": "1",
           "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
    output = tmp_path / "committer.log"
    with output.open("w") as sink:
        committer = subprocess.Popen(["bash", "benchmarks/commit_finished.sh"], cwd=repo, env=env, stdout=sink,
                                     stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for(lambda: any(m.startswith("Rough (1 of 2) report") for m in log(repo)), committer, output)
        trials = "benchmarks/results/{}/trials/{}/{}"
        assert committed(repo, "Family trial random-limited-seed0 finished (frozen 6c58a87)") == [
            *(trials.format("family", "random-limited-seed0", name) for name in ("config.json", "metrics.json")),
            "benchmarks/results/parked/family/random-limited-seed0.tar.gz"]  # removed: the trial is done with it
        assert not (repo / "benchmarks" / "results" / "parked" / "family" / "random-limited-seed0.tar.gz").exists()
        assert committed(repo, "Rough trial nsga3-rough-seed0 finished (frozen 6c58a87)") == [
            trials.format("rough", "nsga3-rough-seed0", name) for name in ("config.json", "metrics.json")]
        assert committed(repo, "Family (1 of 3) report regenerated") == [
            "benchmarks/README.md", "benchmarks/results/family/family.md", "benchmarks/results/family/report.md"]
        # its eval_curves.png not drawn yet (the stand-in writes no README section)
        assert committed(repo, "Budget sensitivity report regenerated") == ["benchmarks/results/sensitivity/report.md"]
        assert committed(repo, "Parked checkpoint of random-run-seed1 removed") == [
            "benchmarks/results/parked/sensitivity/random-run-seed1.tar.gz"]
        assert committed(repo, "Rough (1 of 2) report regenerated") == [
            "benchmarks/README.md", "benchmarks/results/rough/report.md", "benchmarks/results/rough/rough.md"]
        readme = (repo / "benchmarks" / "README.md").read_text()
        assert "<!-- rough:start -->\n1 trials\n<!-- rough:end -->" in readme and "1 trials\n<!-- family:end" in readme
        assert not any("sensitivity: random-run-seed0" in m for m in log(repo))

        with (repo / "recipes" / "compare.py").open("a") as code:  # someone's work in progress
            code.write("# an uncommitted change\n")
        finish(repo, "family", "nsga2-limited-seed0")
        held = "Family (2 of 3) report not regenerated: uncommitted changes in its code"
        wait_for(lambda: held in output.read_text(), committer, output)
        assert "Family trial nsga2-limited-seed0 finished (frozen 6c58a87)" in log(repo)  # the trial still is
        assert not any(m.startswith("Family (2 of 3)") for m in log(repo))
        assert "1 trials\n<!-- family:end" in (repo / "benchmarks" / "README.md").read_text()
    finally:
        os.killpg(committer.pid, signal.SIGTERM)
        committer.wait(10)
