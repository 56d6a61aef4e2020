#!/usr/bin/env bash
# The measurements behind docs/evolution.md (run from the repository root after
# `cargo build --release`). Every step is resumable: `mfprc evolve` resumes or re-exports a
# run from its database, and a screened candidate whose study.csv exists is skipped.
# Outputs go to $OUT (default results/evolution).
#
#   docs/evolution-campaign.sh evolve     # the campaign's evolution (64 x 20, T = Tc = 5000)
#   docs/evolution-campaign.sh screen     # 80 000-step persistence of its (A, B) candidates
#   docs/evolution-campaign.sh faces ID.. # faces studies of the best screened candidates
#   docs/evolution-campaign.sh presets    # paper vs default preset, 3 seeds each (32 x 10)
#   docs/evolution-campaign.sh table      # screen.csv and presets.csv from what exists
#   docs/evolution-campaign.sh paper      # the paper's 64 x 100 (T = Tc = 5000), then its final
#                                         # front's (A, B) members screened like `screen`
set -euo pipefail
M=${MFPRC:-./target/release/mfprc}
OUT=${OUT:-results/evolution}
EVOLVED=$OUT/default-s1
mkdir -p "$OUT/screen" "$OUT/faces" "$OUT/presets"
log() { echo "[$(date +%T)] $*" >&2; }

evolve() {
  log "evolution: 64 x 20 generations, T = Tc = 5000, default preset, seed 1"
  $M evolve --population 64 --generations 20 --steps 5000 --preset default --seed 1 --out "$EVOLVED"
}

# Candidates to screen: every (A, B)-class evaluation from generation FROM on (default 10), and
# every member of the final front with those classes, in id order.
candidates() {
  python3 - "$EVOLVED/results.json" "${1:-10}" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
first = int(sys.argv[2])
front = {m["id"] for m in r["pareto_front"]}
ids = sorted({e["candidate_id"] for e in r["evaluations"]
              if e.get("classes") == ["A", "B"] and (e["generation"] >= first or e["candidate_id"] in front)})
print(" ".join(map(str, ids)))
EOF
}

# The paper's population and generations, then its final front screened at full length.
paper() {
  EVOLVED=$OUT/p64g100-s1
  log "evolution: 64 x 100 generations, T = Tc = 5000, default preset, seed 1"
  $M evolve --population 64 --generations 100 --steps 5000 --preset default --seed 1 --out "$EVOLVED"
  SCREEN=$OUT/p64g100-screen FROM=1000000 screen
  SCREEN=$OUT/p64g100-screen table
}

screen() {
  local ids
  ids=$(candidates "${FROM:-10}")
  log "screening $(echo "$ids" | wc -w) candidates: retrained with T = Tc = 20 000, 80 000 closed-loop steps, final window 5000"
  mkdir -p "${SCREEN:-$OUT/screen}"
  for c in $ids; do
    local dir=${SCREEN:-$OUT/screen}/c$c
    [ -s "$dir/study.csv" ] && continue
    $M study persistence --subject "$EVOLVED:$c" --train-steps 20000 --final-window 5000 --out "$dir" > "$dir.out" 2>&1 \
      || log "candidate $c: the study failed (see $dir.out)"
  done
}

faces() {
  for c in "$@"; do
    local dir=$OUT/faces/c$c
    [ -s "$dir/study.csv" ] && continue
    log "faces study of candidate $c (T = Tc = 20 000)"
    $M study faces --subject "$EVOLVED:$c" --train-steps 20000 --final-window 5000 --out "$dir" > "$dir.out" 2>&1
  done
}

presets() {
  for preset in paper default; do
    for seed in 1 2 3; do
      log "preset $preset, seed $seed: 32 x 10 generations, T = Tc = 5000"
      $M evolve --population 32 --generations 10 --steps 5000 --preset "$preset" --seed "$seed" \
        --out "$OUT/presets/$preset-s$seed" > "$OUT/presets-$preset-s$seed.out" 2>&1
    done
  done
}

table() {
  python3 - "$OUT" "${SCREEN:-$OUT/screen}" <<'EOF'
import csv, glob, json, os, sys
out, screen = sys.argv[1], sys.argv[2]
rows = []
for study in sorted(glob.glob(f"{screen}/c*/study.csv")):
    c = int(study.split("/")[-2][1:])
    jobs = {r["target"]: r for r in csv.DictReader(open(study)) if r["initial"] == "trained"}
    a, b = jobs.get("A"), jobs.get("B")
    if not a or not b:
        continue
    rows.append({
        "candidate": c,
        "class_from_sA": a["attractor"], "speed_A": float(a["speed"]), "E_A": float(a["error_a"]),
        "face_A": a["final_bottom_face"],
        "class_from_sB": b["attractor"], "speed_B": float(b["speed"]), "E_B": float(b["error_b"]),
        "face_B": b["final_bottom_face"],
    })
for r in rows:
    keeps = r["class_from_sA"].split("@")[0] == "A" and r["class_from_sB"].split("@")[0] == "B"
    fast, still = max(r["speed_A"], r["speed_B"]), min(r["speed_A"], r["speed_B"])
    r["keeps_both"] = keeps
    r["eligible"] = keeps and still <= 0.05
    r["crawl_speed"] = fast
rows.sort(key=lambda r: (not r["eligible"], -r["crawl_speed"]))
if rows:
    with open(f"{screen}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader(); w.writerows(rows)
    print(f"{screen}.csv: {len(rows)} screened, {sum(r['keeps_both'] for r in rows)} keep both, "
          f"{sum(r['eligible'] for r in rows)} eligible")
pr = []
for res in sorted(glob.glob(f"{out}/presets/*/results.json")):
    r = json.load(open(res))
    name = res.split("/")[-2]
    hv = [h["hypervolume"] for h in r["history"]]
    ab = sum(1 for e in r["evaluations"] if e.get("classes") == ["A", "B"])
    pr.append({"run": name, "final_hypervolume": hv[-1], "hypervolume_per_generation": " ".join(f"{x:.1f}" for x in hv),
               "AB_candidates": ab, "evaluations": len(r["evaluations"])})
if pr:
    with open(f"{out}/presets.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(pr[0]))
        w.writeheader(); w.writerows(pr)
    print(f"{out}/presets.csv: {len(pr)} runs")
EOF
}

cmd=${1:-all}
shift || true
case "$cmd" in
  evolve) evolve ;;
  screen) screen ;;
  faces) faces "$@" ;;
  presets) presets ;;
  table) table ;;
  paper) paper ;;
  all) evolve; screen; table; presets; table ;;
  *) echo "usage: $0 evolve|screen|faces ID..|presets|table|paper|all" >&2; exit 2 ;;
esac
