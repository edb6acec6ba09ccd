"""Curriculum speed: ask + tell per generation, 4 objectives, against pymoo on the same data.

For n in {50, 1 000, 10 000}: each generation the algorithm asks n commands and is told
objectives for them (uniform random in [0, 1]^4, the same arrays for every contender).
- NSGA-II (ours): full ask + tell (tournament, crossover, mutation, survival of 2n -> n);
  ``backend="auto"`` (moocore's C ranking on the CPU from 1 024 points) and ``backend="torch"``;
- pymoo NSGA2: full ask + tell with the same operator family (UX, GM), duplicate elimination off
  (ours does none; pymoo's default is on, and it dominated pymoo's time at n = 10 000);
- pymoo RankAndCrowding alone: the survival of 2n -> n on the same data;
- MOEA/D (ours): full ask + tell with the Das-Dennis weights nearest n (56, 969, 9 880);
- pymoo MOEAD (Tchebycheff): one generation = n ask/tell of one offspring each (its loop);
- NSGA-III (ours): full ask + tell (random mating, crossover, mutation, reference-direction survival
  of 2n -> n) with the most Das-Dennis directions that n holds (35, 969, 9 880);
- pymoo NSGA3: full ask + tell with the same directions and operators (UX, GM), duplicate
  elimination off, n <= 1 000 (at 10 000 its [2n, R] distance matrix alone is 1.6 GB).
Median over generations after a warm-up; figures to benchmarks/README.md.

    python benchmarks/curriculum_speed.py [--sizes 50 1000 10000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from pymoo.algorithms.moo.moead import MOEAD
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.moo.nsga3 import NSGA3
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.decomposition.tchebicheff import Tchebicheff
from pymoo.operators.crossover.ux import UX
from pymoo.operators.mutation.gauss import GM
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding

from mol_torchrl.cli import first_paragraph
from mol_torchrl.curriculum import MOEADCurriculum, NSGA2Curriculum, NSGA3Curriculum, das_dennis, partitions_for
from mol_torchrl.task import CommandSpace

try:
    from benchmarks.report import write_section
except ImportError:
    from report import write_section

M = 4


class Commands(Problem):
    def __init__(self):
        super().__init__(n_var=3, n_obj=M, xl=-1.0, xu=1.0)


def data(n, generations, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.random((n, M)) for _ in range(generations)]


def time_ours(algo, batches):
    times = []
    for f in batches:
        start = time.perf_counter()
        pop = algo.ask()
        pop["objectives"] = torch.as_tensor(f[: pop.shape[0]], dtype=torch.float32)
        algo.tell(pop)
        times.append(time.perf_counter() - start)
    return statistics.median(times[2:])


def time_pymoo_nsga2(n, batches):
    # no duplicate elimination: ours does none, and pymoo's default O(n^2) check dominated at n = 10 000
    return time_pymoo(NSGA2(pop_size=n, crossover=UX(), mutation=GM(), eliminate_duplicates=False), batches)


def time_pymoo(algo, batches):
    algo.setup(Commands(), seed=0)
    times = []
    for f in batches:
        start = time.perf_counter()
        pop = algo.ask()
        pop.set("F", f[: len(pop)])
        algo.tell(infills=pop)
        times.append(time.perf_counter() - start)
    return statistics.median(times[2:])


def time_pymoo_survival(n, batches):
    survival, problem, times = RankAndCrowding(), Commands(), []
    for f in batches:
        merged = Population.new(F=np.concatenate((f, np.random.default_rng(1).random((n, M)))))
        start = time.perf_counter()
        survival.do(problem, merged, n_survive=n)
        times.append(time.perf_counter() - start)
    return statistics.median(times[2:])


def time_pymoo_moead(n_weights, partitions, batches):
    from pymoo.util.ref_dirs import get_reference_directions

    algo = MOEAD(get_reference_directions("das-dennis", M, n_partitions=partitions), n_neighbors=20,
                 decomposition=Tchebicheff(), crossover=UX(), mutation=GM())
    algo.setup(Commands(), seed=0)
    pop = algo.ask()  # the initial population, evaluated at once
    pop.set("F", batches[0][: len(pop)])
    algo.tell(infills=pop)
    times = []
    for f in batches[1:]:
        start = time.perf_counter()
        for i in range(n_weights):  # one generation: one offspring per subproblem, one at a time
            off = algo.ask()  # a single Individual
            off.set("F", f[i])
            algo.tell(infills=off)
        times.append(time.perf_counter() - start)
    return statistics.median(times[1:]) if len(times) > 1 else times[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 1000, 10000])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(2)
    space = CommandSpace()
    rows = ["| n | method | ms per generation | vs pymoo NSGA2 |", "|---|---|---|---|"]
    for n in args.sizes:
        gens = 12 if n <= 1000 else 6
        batches = data(n, gens)
        results = {
            "NSGA-II (ours, auto)": time_ours(NSGA2Curriculum(space, n, seed=0), batches),
            "NSGA-II (ours, torch ranking)": time_ours(NSGA2Curriculum(space, n, seed=0, backend="torch"), batches),
            "pymoo NSGA2 (ask + tell)": time_pymoo_nsga2(n, batches),
            "pymoo RankAndCrowding (survival only)": time_pymoo_survival(n, batches),
        }
        h = partitions_for(n, M)
        k = das_dennis(h, M).shape[0]
        moead_batches = data(k, 6 if n <= 1000 else 3)
        results[f"MOEA/D (ours, {k} weights)"] = time_ours(MOEADCurriculum(space, n, seed=0), moead_batches)
        if n <= 1000:
            results[f"pymoo MOEAD (Tchebycheff, {k} weights)"] = time_pymoo_moead(k, h, data(k, 3))
        nsga3 = NSGA3Curriculum(space, n, seed=0)
        r = nsga3.reference_directions.shape[0]
        results[f"NSGA-III (ours, {r} directions)"] = time_ours(nsga3, batches)
        if n <= 1000:
            pymoo_nsga3 = NSGA3(nsga3.reference_directions.cpu().numpy(), pop_size=n, crossover=UX(), mutation=GM(),
                                eliminate_duplicates=False)
            results[f"pymoo NSGA3 (ask + tell, {r} directions)"] = time_pymoo(pymoo_nsga3, batches)
        ref = results["pymoo NSGA2 (ask + tell)"]
        for name, seconds in results.items():
            print(f"n={n:6d} {name:42s} {seconds * 1e3:10.2f} ms   {seconds / ref:6.2f}x pymoo NSGA2", flush=True)
            rows.append(f"| {n} | {name} | {seconds * 1e3:.2f} | {seconds / ref:.2f}x |")
    text = (
        "Objectives uniform in [0, 1]^4; 2 CPU threads; median over generations after a warm-up. pymoo MOEAD "
        "runs one offspring per ask/tell (its own loop), so a generation is n of them; at n = 10 000 it is "
        "skipped (minutes per generation); so is pymoo NSGA3 (its [2n, R] distance matrix: 1.6 GB).\n\n"
        + "\n".join(rows)
    )
    if not args.no_write:
        write_section("curriculum_speed", text)


if __name__ == "__main__":
    main()
