import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# inductor compiles in the compiling process (here and in every process the tests start), not in a
# pool of fresh interpreters that each import torch first: on 2 cores, the other busy with the other
# worker, the pool cost the compiled-update test 59 CPU-s against 48 (tests/test_ppo.py, a cold
# cache, measured side by side)
os.environ.setdefault("TORCHINDUCTOR_COMPILE_THREADS", "1")

ALL_CORES = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
SHARE = ALL_CORES  # this worker's share of the cores (set in pytest_configure)


def pytest_configure(config):
    """Under xdist, each worker gets its own share of this process's cores (on 2 cores: one each),
    and so does everything it starts: a run's "all cores" (its CPU affinity) is then its worker's
    share. Unpinned, two workers' runs each spread MuJoCo's pool and PPO over every core, and the
    oversubscribed pools cost 17-25 % more time (the smoke runs of tests/test_recipe.py, -n 2).
    Tests marked ``parallel`` start parallel work of their own and get every core."""
    global SHARE
    if os.environ.get("PYTEST_XDIST_WORKER") is not None or not config.getoption("numprocesses", None):
        import torch  # in a process that runs tests (xdist's controller runs none: it spares the import)

        torch.set_num_threads(1)  # MuJoCo's pool owns the cores; torch ops here are tiny
    config.addinivalue_line("markers", "parallel: the test starts parallel work of its own (a browser, a Ray "
                                       "cluster, trials or env workers at once): it runs on every core")
    worker, count = os.environ.get("PYTEST_XDIST_WORKER"), int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if worker is not None and ALL_CORES is not None and 2 <= count <= len(ALL_CORES):
        SHARE = ALL_CORES[int(worker.removeprefix("gw")) % count::count]


# long tests without the ``parallel`` marker (a wheel built and installed, the docs site built)
FIRST = ("tests/test_wheel.py", "tests/test_docs.py")


def pytest_collection_modifyitems(items):
    """The long tests first, then the rest in their order (longest-processing-time-first
    scheduling): a run then ends on short tests on both workers, not on one long test on one (the
    wheel's 18 s, last in file order, once ended a run with the other worker idle)."""
    items.sort(key=lambda item: not (item.get_closest_marker("parallel") or item.nodeid.startswith(FIRST)))


@pytest.hookimpl(tryfirst=True)  # before the test's fixtures are set up
def pytest_runtest_setup(item):
    """Each test (its fixtures included) on its worker's share of the cores, a ``parallel`` one on all."""
    if ALL_CORES is not None:
        os.sched_setaffinity(0, ALL_CORES if item.get_closest_marker("parallel") else SHARE)


@pytest.fixture
def rng():
    import torch

    return torch.Generator().manual_seed(0)
