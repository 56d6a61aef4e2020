"""The paper's setup in DEAP 1.4.4 (the reference for the Paper preset).

    pip install deap==1.4.4 pymoo==0.6.2
    python deap_paper.py zdt1 1.1,1.1 [last_seed [first_seed]]

mu = lambda = 64, eaMuPlusLambda for 100 generations (6 464 evaluations), initial population
uniform in bounds, varOr with cxpb 0.7 / mutpb 0.3, cxSimulatedBinaryBounded(eta=20),
mutation resampling each gene uniformly with probability 1/n, selNSGA2 survival.
pymoo supplies the problem functions and the hypervolume. Prints the median final
hypervolume and the per-seed values (seeds first_seed..=last_seed, default 1..=10).
Not part of the tests.
"""
import random
import sys

import numpy as np
from deap import algorithms, base, creator, tools
from pymoo.indicators.hv import HV
from pymoo.problems import get_problem

N_VAR_ZDT = {"zdt1": 30, "zdt2": 30, "zdt3": 30, "zdt4": 10, "zdt6": 10}
K_DTLZ = {"dtlz1": 5, "dtlz7": 20}


def mut_resample(ind, low, up, indpb):
    for i in range(len(ind)):
        if random.random() < indpb:
            ind[i] = random.uniform(low[i], up[i])
    return (ind,)


def run(name, seed, n_obj=3):
    if name.startswith("zdt"):
        n, m = N_VAR_ZDT[name], 2
        prob = get_problem(name, n_var=n)
    else:
        m = n_obj
        n = m + K_DTLZ.get(name, 10) - 1
        prob = get_problem(name, n_var=n, n_obj=m)
    low, up = list(prob.xl), list(prob.xu)
    if not hasattr(creator, "FitnessMin%d" % m):
        creator.create("FitnessMin%d" % m, base.Fitness, weights=(-1.0,) * m)
        creator.create("Ind%d" % m, list, fitness=getattr(creator, "FitnessMin%d" % m))
    Ind = getattr(creator, "Ind%d" % m)
    tb = base.Toolbox()
    tb.register("ind", lambda: Ind(random.uniform(lo, hi) for lo, hi in zip(low, up)))
    tb.register("pop", tools.initRepeat, list, tb.ind)
    tb.register("evaluate", lambda x: tuple(prob.evaluate(np.array([x]))[0]))
    tb.register("mate", tools.cxSimulatedBinaryBounded, eta=20.0, low=low, up=up)
    tb.register("mutate", mut_resample, low=low, up=up, indpb=1.0 / n)
    tb.register("select", tools.selNSGA2)
    random.seed(seed)
    pop = tb.pop(n=64)
    pop, _ = algorithms.eaMuPlusLambda(pop, tb, mu=64, lambda_=64, cxpb=0.7, mutpb=0.3, ngen=100, verbose=False)
    return np.array([ind.fitness.values for ind in pop])


if __name__ == "__main__":
    name, ref = sys.argv[1], [float(x) for x in sys.argv[2].split(",")]
    last = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    first = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    hvs = [HV(ref_point=np.array(ref))(run(name, s)) for s in range(first, last + 1)]
    print(name, "deap-paper", "median %.4f" % np.median(hvs), " ".join("%.4f" % h for h in hvs))
