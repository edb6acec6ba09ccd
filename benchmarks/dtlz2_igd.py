"""Optimiser quality: our NSGA-II and MOEA/D against pymoo's on DTLZ2 with 4 objectives.

Same problem (DTLZ2, 13 variables), same evaluation budget (population x generations), same
operator family on both sides (uniform crossover with probability 0.9, Gaussian mutation with
per-variable probability 1/13 and sigma 0.1 of the range), 5 seeds; IGD of the final population
against DTLZ2's true front (455 Das-Dennis points on the unit sphere), median over seeds. pymoo's
MOEA/D is given the Tchebycheff decomposition explicitly (it would pick PBI above 2 objectives).

    python benchmarks/dtlz2_igd.py [--generations 200] [--seeds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from pymoo.algorithms.moo.moead import MOEAD
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.decomposition.tchebicheff import Tchebicheff
from pymoo.indicators.igd import IGD
from pymoo.operators.crossover.ux import UX
from pymoo.operators.mutation.gauss import GM
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.util.ref_dirs import get_reference_directions

from mol_torchrl.cli import first_paragraph
from mol_torchrl.curriculum import MOEADCurriculum, NSGA2Curriculum, Schedule
from mol_torchrl.task import CommandSpace

try:
    from benchmarks.report import write_section
except ImportError:
    from report import write_section

N_VAR, N_OBJ, PARTITIONS = 13, 4, 5  # 56 weights for MOEA/D; NSGA-II gets the same population
CROSSOVER, MUTATION, SIGMA = 0.9, 1 / 13, 0.1


def ours(cls, problem, generations, seed, **kwargs):
    space = CommandSpace(low=[0.0] * N_VAR, high=[1.0] * N_VAR, names=[f"x{i}" for i in range(N_VAR)])
    schedules = dict(
        crossover=Schedule((CROSSOVER,), at=(0,)),
        mutation=Schedule((MUTATION,), at=(0,)),
        strength=Schedule((SIGMA / 0.5,), at=(0,)),  # strength is relative to the half range (0.5)
    )
    algo = cls(space, 56, num_objectives=N_OBJ, seed=seed, **schedules, **kwargs)
    for _ in range(generations):
        pop = algo.ask()
        f = problem.evaluate(pop["command"].double().numpy())
        pop["objectives"] = torch.as_tensor(-f, dtype=torch.float32)  # we maximise
        algo.tell(pop)
    return -algo.population()["objectives"].double().numpy()


def theirs(algorithm, problem, generations, seed):
    result = minimize(problem, algorithm, ("n_gen", generations), seed=seed, verbose=False)
    return result.pop.get("F")


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--generations", type=int, default=200)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()

    problem = get_problem("dtlz2", n_var=N_VAR, n_obj=N_OBJ)
    igd = IGD(problem.pareto_front(get_reference_directions("das-dennis", N_OBJ, n_partitions=12)))
    ref_dirs = get_reference_directions("das-dennis", N_OBJ, n_partitions=PARTITIONS)
    runs = {
        "NSGA-II (ours)": lambda s: ours(NSGA2Curriculum, problem, args.generations, s),
        "NSGA-II (pymoo)": lambda s: theirs(
            NSGA2(pop_size=56, crossover=UX(prob=CROSSOVER), mutation=GM(sigma=SIGMA, prob_var=MUTATION)),
            problem, args.generations, s),
        "MOEA/D (ours)": lambda s: ours(MOEADCurriculum, problem, args.generations, s, partitions=PARTITIONS),
        "MOEA/D (pymoo, Tchebycheff)": lambda s: theirs(
            MOEAD(ref_dirs, n_neighbors=20, decomposition=Tchebicheff(), crossover=UX(prob=CROSSOVER),
                  mutation=GM(sigma=SIGMA, prob_var=MUTATION)),
            problem, args.generations, s),
    }
    results = {}
    for name, run in runs.items():
        values, start = [], time.perf_counter()
        for seed in range(args.seeds):
            values.append(float(igd(run(seed))))
        results[name] = (statistics.median(values), values, time.perf_counter() - start)
        print(f"{name:30s} median IGD {results[name][0]:.4f}  per seed {np.round(values, 4).tolist()}  "
              f"({results[name][2]:.1f} s)", flush=True)

    rows = ["| algorithm | median IGD | IGD per seed | ours / pymoo |", "|---|---|---|---|"]
    for name, (median, values, _) in results.items():
        ref = results[name.replace("(ours)", "(pymoo)") if "NSGA" in name else "MOEA/D (pymoo, Tchebycheff)"][0]
        ratio = f"{median / ref:.2f}x" if "(ours)" in name else ""
        rows.append(f"| {name} | {median:.4f} | {', '.join(f'{v:.4f}' for v in values)} | {ratio} |")
    text = (
        f"DTLZ2, {N_VAR} variables, {N_OBJ} objectives; population 56, {args.generations} generations "
        f"({56 * args.generations} evaluations), {args.seeds} seeds; operators on both sides: uniform crossover "
        f"p={CROSSOVER}, Gaussian mutation p_var={MUTATION:.3f}, sigma={SIGMA} of the range.\n\n" + "\n".join(rows)
    )
    print(text)
    if not args.no_write:
        write_section("dtlz2_igd", text)


if __name__ == "__main__":
    main()
