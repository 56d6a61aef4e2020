"""Regenerates deap_selection.json: DEAP 1.4.4 selNSGA2 on random pools.

    pip install deap==1.4.4
    python gen_deap_selection.py 400 > deap_selection.json

Small integer objectives give many ties, duplicates and zero ranges; the 3-objective cases
maximise their second objective (DEAP ranks on weighted values, crowds on raw values).
Not part of the tests: the Rust test only reads the JSON.
"""
import json
import random
import sys

from deap import base, creator, tools

creator.create("F2", base.Fitness, weights=(-1.0, -1.0))
creator.create("F3", base.Fitness, weights=(-1.0, 1.0, -1.0))
creator.create("I2", list, fitness=creator.F2)
creator.create("I3", list, fitness=creator.F3)

random.seed(42)
cases = []
for _ in range(int(sys.argv[1]) if len(sys.argv) > 1 else 400):
    m = random.choice([2, 3])
    n = random.randint(1, 40)
    k = random.randint(1, n)
    vmax = random.choice([1, 2, 3, 5, 10, 1000, None])
    if vmax is None:
        pts = [[random.random() for _ in range(m)] for _ in range(n)]
    else:
        pts = [[float(random.randint(0, vmax)) for _ in range(m)] for _ in range(n)]
    Ind = creator.I2 if m == 2 else creator.I3
    inds = []
    for i, p in enumerate(pts):
        ind = Ind([i])
        ind.fitness.values = tuple(p)
        inds.append(ind)
    sel = tools.selNSGA2(inds, k)
    cases.append({
        "k": k,
        "points": pts,
        "dirs": ["min", "min"] if m == 2 else ["min", "max", "min"],
        "selected": [ind[0] for ind in sel],
        "crowding": [d if d != float("inf") else "inf" for d in (ind.fitness.crowding_dist for ind in sel)],
    })
json.dump(cases, sys.stdout, separators=(",", ":"))
