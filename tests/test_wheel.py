"""The package as a user installs it: ``python -m build`` makes an sdist and a wheel (built from the
sdist, so the sdist is complete too); the wheel, installed into a fresh venv outside the clone,
imports every module, builds the env for both robots and every scenario, and trains the smoke
preset through its console script, with no file of the clone read (an audit hook refuses any).

The fresh venv gets the third-party packages of this one through a ``.pth`` line (installing torch,
TorchRL and MuJoCo again would take minutes and the network); this venv's own mol_torchrl is an
editable install, whose finder a ``.pth``-added directory does not run, so the only mol_torchrl the
fresh venv sees is the wheel's (the child checks where each module came from)."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHILD = textwrap.dedent("""
    import importlib, json, pkgutil, sys, warnings
    from pathlib import Path
    root, venv, out, dependencies = (Path(a) for a in sys.argv[1:5])

    def refuse_the_clone(event, args):
        if event == "open" and args and isinstance(args[0], (str, bytes, Path)):
            path = Path(args[0] if not isinstance(args[0], bytes) else args[0].decode())
            inside = lambda folder: path == folder or folder in path.parents
            if path.is_absolute() and inside(root) and not inside(dependencies):  # the venv may sit in the clone
                raise RuntimeError(f"read from the clone: {path}")
    sys.addaudithook(refuse_the_clone)

    import mol_torchrl
    assert Path(mol_torchrl.__file__).is_relative_to(venv), mol_torchrl.__file__
    names = [m.name for m in pkgutil.walk_packages(mol_torchrl.__path__, "mol_torchrl.")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the deprecation shims warn at import
        for name in names:
            module = importlib.import_module(name)
            assert Path(module.__file__).is_relative_to(venv), module.__file__
    from mol_torchrl.envs import ROBOTS, SCENARIOS, QuadrupedEnv
    for robot in ROBOTS:
        for scenario in SCENARIOS:
            assert QuadrupedEnv(2, scenario, robot=robot, seed=0).reset()["observation"].shape == (2, 45)
    from mol_torchrl.recipes.ppo_mol import main
    metrics = main(["--preset", "smoke", "--episode-steps", "10", "--out", str(out)])
    print(json.dumps({"modules": names, "simulations": metrics["simulations"]}))
""")


def test_the_wheel_installs_and_trains_outside_the_clone(tmp_path):
    pytest.importorskip("build", reason="python -m build needs the build package (the dev extra)")
    source = tmp_path / "source"  # the tracked files: the build writes its egg-info beside them
    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True)
    for name in tracked.stdout.split("\0"):
        if name and not name.startswith(("benchmarks/results/", "docs/assets/")) and (ROOT / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(source)],
                   capture_output=True, text=True, check=True)
    wheel, = dist.glob("mol_torchrl-*.whl")
    assert len(list(dist.glob("mol_torchrl-*.tar.gz"))) == 1

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, capture_output=True, text=True)

    env = {"PATH": f"{venv / 'bin'}:{os.environ['PATH']}", "HOME": str(tmp_path), "MUJOCO_GL": "egl"}
    child = [str(python), "-I", "-c", CHILD, str(ROOT), str(venv), str(tmp_path / "run"),
             sysconfig.get_paths()["purelib"]]
    done = subprocess.run(child, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    packages = {p.parent.relative_to(ROOT).as_posix().replace("/", ".")
                for p in (ROOT / "mol_torchrl").rglob("__init__.py")}
    shipped = set(result["modules"]) | {"mol_torchrl"}
    assert packages <= shipped, packages - shipped  # pyproject.toml's package list is every package
    assert "mol_torchrl.recipes.ppo_mol" in result["modules"] and result["simulations"] == 48
    version = subprocess.run([str(venv / "bin" / "mol-torchrl-train"), "--version"], cwd=tmp_path, env=env,
                             capture_output=True, text=True)
    assert version.returncode == 0 and "(mol_torchrl " in version.stdout, version.stderr[-2000:]
