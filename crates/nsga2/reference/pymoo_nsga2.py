"""pymoo 0.6.2's NSGA2 defaults at pop 64 (the bar for the Default preset).

    pip install pymoo==0.6.2
    python pymoo_nsga2.py zdt1 1.1,1.1 [last_seed]

NSGA2(pop_size=64) with its defaults (binary tournament, SBX eta 15 prob 0.9, PM eta 20,
duplicate elimination, rank-and-crowding survival) for 101 generations counting the initial
one, i.e. 6 464 evaluations. Prints the median final hypervolume and the per-seed values
(seeds 1..=last_seed, default 10). Not part of the tests.
"""
import sys

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.problems import get_problem

N_VAR_ZDT = {"zdt1": 30, "zdt2": 30, "zdt3": 30, "zdt4": 10, "zdt6": 10}
K_DTLZ = {"dtlz1": 5, "dtlz7": 20}

name, ref = sys.argv[1], [float(x) for x in sys.argv[2].split(",")]
last = int(sys.argv[3]) if len(sys.argv) > 3 else 10
if name.startswith("zdt"):
    prob = get_problem(name, n_var=N_VAR_ZDT[name])
else:
    prob = get_problem(name, n_var=3 + K_DTLZ.get(name, 10) - 1, n_obj=3)
hvs = []
for seed in range(1, last + 1):
    res = minimize(prob, NSGA2(pop_size=64), ("n_gen", 101), seed=seed, verbose=False)
    hvs.append(HV(ref_point=np.array(ref))(res.pop.get("F")))
print(name, "pymoo", "median %.4f" % np.median(hvs), " ".join("%.4f" % h for h in hvs))
