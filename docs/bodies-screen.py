"""Tallies of docs/bodies-screen.sh (docs/bodies.md, "Why the other bodies rarely train").

    python3 docs/bodies-screen.py tally DIR NAME...
        A markdown table: per screen run DIR/NAME, generation 0's evaluations, how many closed
        loops A were classified A and B classified B, how many diverged, and the median over
        its candidates (DIR/tf/NAME/ID/summary.json, `mfprc reproduce`) of the readout's
        teacher-forced NRMSE on target A and on B (the larger of the two channels).
    python3 docs/bodies-screen.py combos RUNS OUT RUN...
        Every A half (the 8 genes of d_A) of RUNS/RUN's evaluations whose loop A was classified
        A with every B half whose loop B was classified B, each evaluated under the first run's
        evaluation config (`mfprc reproduce --config --phenotype`, two at once), and the
        classes of their closed loops.
"""
import collections
import concurrent.futures
import csv
import json
import os
import re
import statistics
import subprocess
import sys

BIN = os.environ.get("MFPRC_BIN", "target/release")
HALF = {"A": (1, 2), "B": (3, 4)}
KINDS = ("a", "omega", "phi", "b")


def tally(directory, names):
    print("| body | generation 0 | A | B | (A, B) | diverged | teacher-forced NRMSE, A | B |")
    print("|---|---|---|---|---|---|---|---|")
    for name in names:
        with open(os.path.join(directory, name, "evaluations.csv")) as f:
            rows = [r for r in csv.DictReader(f) if r["generation"] == "0"]
        a = sum(r["class_a"] == "A" for r in rows)
        b = sum(r["class_b"] == "B" for r in rows)
        both = sum(r["class_a"] == "A" and r["class_b"] == "B" for r in rows)
        diverged = sum("diverged" in r["failure"] for r in rows)
        fits = [[], []]
        for row in rows:
            path = os.path.join(directory, "tf", name, row["candidate_id"], "summary.json")
            with open(path) as f:
                readout = json.load(f)["evaluation"].get("readout")
            if readout:
                for k in range(2):
                    fits[k].append(max(readout["teacher_forced_nrmse"][k]))
        medians = [f"{statistics.median(x):.3f}" if x else "none" for x in fits]
        print(f"| {name} | {len(rows)} | {a} | {b} | {both} | {diverged} | {medians[0]} | {medians[1]} |")


def eval_config(spec_toml):
    """The run spec's `[evaluation*]` sections as an evaluation config: the prefix stripped,
    `kind` left out."""
    out, keep = [], False
    for line in spec_toml.splitlines():
        header = re.match(r"^(\[\[?)([^\]]+)(\]\]?)$", line)
        if header:
            keep = header.group(2).startswith("evaluation")
            sub = header.group(2)[len("evaluation"):].lstrip(".")
            if keep and sub:
                out.append(header.group(1) + sub + header.group(3))
            continue
        if keep and not line.startswith("kind"):
            out.append(line)
    return "\n".join(out) + "\n"


def combos(runs_dir, out, runs):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(runs_dir, runs[0], "results.json")) as f:
        config = eval_config(json.load(f)["spec_toml"])
    config_path = os.path.join(out, "config.toml")
    with open(config_path, "w") as f:
        f.write(config)
    halves = {"A": {}, "B": {}}
    for run in runs:
        with open(os.path.join(runs_dir, run, "evaluations.csv")) as f:
            for row in csv.DictReader(f):
                for target, column in (("A", "class_a"), ("B", "class_b")):
                    if row[column] == target:
                        genes = tuple(float(row[f"{k}{c}"]) for k in KINDS for c in HALF[target])
                        halves[target][genes] = f"{run}:{row['candidate_id']}"
    jobs = []
    for ga in halves["A"]:
        for gb in halves["B"]:
            phenotype = {k: [ga[2 * i], ga[2 * i + 1], gb[2 * i], gb[2 * i + 1]] for i, k in enumerate(KINDS)}
            jobs.append(phenotype)

    def run(index):
        folder = os.path.join(out, str(index))
        path = os.path.join(out, f"{index}.json")
        with open(path, "w") as f:
            json.dump(jobs[index], f)
        subprocess.run(
            [f"{BIN}/mfprc", "reproduce", "--config", config_path, "--phenotype", path, "--out", folder],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        try:
            with open(os.path.join(folder, "summary.json")) as f:
                loops = json.load(f)["evaluation"].get("closed_loop") or [None, None]
        except (OSError, ValueError):
            return ("no result", "no result")
        return tuple(
            ((loop or {}).get("classification") or {}).get("class", "failed") for loop in loops
        )

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        classes = list(pool.map(run, range(len(jobs))))
    counts = collections.Counter(classes)
    print(f"{len(halves['A'])} A halves x {len(halves['B'])} B halves = {len(jobs)} phenotypes")
    print(f"loop A classified A: {sum(c[0] == 'a' for c in classes)}; "
          f"loop B classified B: {sum(c[1] == 'b' for c in classes)}")
    for (a, b), n in counts.most_common():
        print(f"  A {a}, B {b}: {n}")


if __name__ == "__main__":
    if sys.argv[1] == "tally":
        tally(sys.argv[2], sys.argv[3:])
    elif sys.argv[1] == "combos":
        combos(sys.argv[2], sys.argv[3], sys.argv[4:])
