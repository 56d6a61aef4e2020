#!/bin/bash
# mfprc on a Slurm allocation: the coordinator on the first node, one worker on every node
# (one evaluation per allocated CPU), the run submitted and watched, then a clean shutdown.
#
#   sbatch deploy/slurm/mfprc.sbatch my-run.toml        # or: sbatch deploy/slurm/mfprc.sbatch --quick
#
# The job's exit status is the run's: 0 when it finished, non-zero when it failed, was
# cancelled, or the job ended first (time limit, scancel). Submit the same command again
# (same spec, same state folder) and the coordinator restores every unfinished run from its
# database, and this script watches that run instead of submitting a new one.
# Step by step, and where the binaries come from: deploy/slurm/README.md, docs/deploy.md.
#
# Change these for your cluster and run. Every node runs one worker with --cpus-per-task CPUs.
#SBATCH --job-name=mfprc
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=08:00:00
#SBATCH --output=mfprc-%j.out
# Ask for SIGTERM to this script 3 minutes before the time limit, so the workers hand back
# their jobs (up to 60 s) and the coordinator closes its database before Slurm kills anything.
#SBATCH --signal=B:TERM@180
##SBATCH --partition=compute
##SBATCH --account=my-project
##SBATCH --mem-per-cpu=256M
##SBATCH --hint=nomultithread    # one evaluation per core instead of per hardware thread
#
# Environment (all optional):
#   MFPRC_BIN        folder with mfprc, mfprc-coordinator, mfprc-worker
#                    (default: where `mfprc-coordinator` is on PATH, else ~/.cargo/bin)
#   MFPRC_STATE_DIR  database, token, address and logs; must be on a filesystem every node
#                    sees (default: $SLURM_SUBMIT_DIR/mfprc-state)
#   MFPRC_DRAIN_S    seconds a worker finishes running evaluations on shutdown (default 60)

set -euo pipefail

if [[ $# -lt 1 ]]; then
    echo "usage: sbatch mfprc.sbatch SPEC.toml | --quick" >&2
    exit 2
fi
if [[ -z ${SLURM_JOB_ID-} ]]; then
    echo "mfprc.sbatch: run it with sbatch (or inside salloc)" >&2
    exit 2
fi

# --- binaries ---------------------------------------------------------------------------
if [[ -z ${MFPRC_BIN-} ]]; then
    if found=$(command -v mfprc-coordinator); then
        MFPRC_BIN=$(dirname "$found")
    else
        MFPRC_BIN=$HOME/.cargo/bin
    fi
fi
for b in mfprc mfprc-coordinator mfprc-worker; do
    if [[ ! -x $MFPRC_BIN/$b ]]; then
        echo "mfprc.sbatch: $MFPRC_BIN/$b not found (set MFPRC_BIN; see deploy/slurm/README.md)" >&2
        exit 2
    fi
done
# Read by the worker tasks (srun passes the environment on); not MFPRC_* so the daemons
# never mistake them for their own settings.
export JOB_MFPRC_BIN=$MFPRC_BIN

# --- the run spec -----------------------------------------------------------------------
cd "${SLURM_SUBMIT_DIR:-$PWD}"
spec_args=()
if [[ $1 == --quick ]]; then
    spec_args=(--quick)
    spec_key="--quick"
else
    spec=$(realpath -- "$1")
    [[ -r $spec ]] || { echo "mfprc.sbatch: cannot read $1" >&2; exit 2; }
    spec_args=("$spec")
    spec_key=$(cat -- "$spec")
fi
shift
spec_args+=("$@") # anything else goes to `mfprc submit` (--seed 7, --set key=value, ...)
spec_key+=" $*"

# --- state: database, token, address, logs ----------------------------------------------
state=${MFPRC_STATE_DIR:-${SLURM_SUBMIT_DIR:-$PWD}/mfprc-state}
mkdir -p "$state"
chmod 0700 "$state"
token_file=$state/token
addr_file=$state/coordinator-addr
# A fresh token per job, readable by you only (the folder is on a shared filesystem).
(
    umask 077
    od -An -N32 -tx1 /dev/urandom | tr -d ' \n' >"$token_file.tmp"
    mv -f "$token_file.tmp" "$token_file"
)
rm -f "$addr_file"
drain_s=${MFPRC_DRAIN_S:-60}

nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST")
first=$(head -n1 <<<"$nodes")
nnodes=$(wc -l <<<"$nodes")

coord_pid=
workers_pid=
watch_pid=
stopped=0
stop_all() {
    [[ $stopped == 1 ]] && return
    stopped=1
    if [[ -n $watch_pid ]]; then kill "$watch_pid" 2>/dev/null || true; fi
    # Workers first (they hand back what they cannot finish), then the coordinator.
    # srun passes SIGTERM on to its tasks.
    if [[ -n $workers_pid ]] && kill -0 "$workers_pid" 2>/dev/null; then
        kill -TERM "$workers_pid" 2>/dev/null || true
        wait "$workers_pid" || true
    fi
    if [[ -n $coord_pid ]] && kill -0 "$coord_pid" 2>/dev/null; then
        kill -TERM "$coord_pid" 2>/dev/null || true
        wait "$coord_pid" || true
    fi
}
# shellcheck disable=SC2317  # called by the trap below
on_signal() {
    echo "mfprc.sbatch: signal received; stopping workers and coordinator (resubmit to resume)"
    stop_all
    exit 143
}
trap on_signal TERM INT
trap stop_all EXIT

# --- the coordinator, on the first node -------------------------------------------------
# Port 0: the coordinator picks a free port and writes host:port to the address file.
# --overlap lets it share the first node's CPUs with that node's worker (it needs little).
srun --overlap --nodes=1 --ntasks=1 --cpus-per-task=1 -w "$first" \
    "$MFPRC_BIN/mfprc-coordinator" --listen 0.0.0.0:0 --addr-file "$addr_file" --database "$state/coordinator.sqlite" --token-file "$token_file" --log-format json \
    >>"$state/coordinator-$SLURM_JOB_ID.log" 2>&1 &
coord_pid=$!

for _ in $(seq 600); do
    [[ -s $addr_file ]] && break
    if ! kill -0 "$coord_pid" 2>/dev/null; then
        echo "mfprc.sbatch: the coordinator exited; see $state/coordinator-$SLURM_JOB_ID.log" >&2
        exit 1
    fi
    sleep 0.5
done
[[ -s $addr_file ]] || { echo "mfprc.sbatch: no coordinator address after 300 s" >&2; exit 1; }
addr=$(<"$addr_file")
url=http://$first:${addr##*:}
export JOB_MFPRC_URL=$url JOB_MFPRC_TOKEN_FILE=$token_file JOB_MFPRC_DRAIN_S=$drain_s
until "$MFPRC_BIN/mfprc" health --coordinator "$url" >/dev/null 2>&1; do
    kill -0 "$coord_pid" 2>/dev/null || { echo "mfprc.sbatch: the coordinator exited" >&2; exit 1; }
    sleep 1
done
echo "coordinator on $url (database $state/coordinator.sqlite)"

# --- one worker per node ----------------------------------------------------------------
# Since Slurm 22.05 srun does not inherit --cpus-per-task from sbatch: pass it explicitly.
# The single quotes matter: $SLURM_CPUS_ON_NODE and $SLURMD_NODENAME are each node's own.
# shellcheck disable=SC2016  # expanded by each node's bash, not here
srun --overlap --nodes="$nnodes" --ntasks="$nnodes" --ntasks-per-node=1 --cpus-per-task="${SLURM_CPUS_PER_TASK:-1}" --kill-on-bad-exit=0 \
    bash -c 'exec "$JOB_MFPRC_BIN/mfprc-worker" --coordinator "$JOB_MFPRC_URL" --token-file "$JOB_MFPRC_TOKEN_FILE" --capacity "$SLURM_CPUS_ON_NODE" --name "$SLURMD_NODENAME" --drain-timeout-s "$JOB_MFPRC_DRAIN_S" --log-format json' \
    >>"$state/workers-$SLURM_JOB_ID.log" 2>&1 &
workers_pid=$!

# --- submit and watch -------------------------------------------------------------------
# The idempotency key names this spec in this state folder: a resubmitted job sends the same
# key and gets the run the first job created (restored from the database) instead of a new
# one. Set MFPRC_RUN_KEY to choose it yourself (e.g. to run the same spec twice).
key=${MFPRC_RUN_KEY:-slurm-$(printf '%s\n%s' "$state" "$spec_key" | sha256sum | cut -c1-32)}
run_id=$("$MFPRC_BIN/mfprc" submit "${spec_args[@]}" --idempotency-key "$key" --coordinator "$url" --token-file "$token_file" --quiet)
echo "run $run_id (idempotency key $key)"

# Exit status of `mfprc watch`: 0 finished, 3 failed, 4 cancelled, 5 cut off (coordinator
# gone), 1 other errors.
status=0
"$MFPRC_BIN/mfprc" watch "$run_id" --coordinator "$url" --token-file "$token_file" &
watch_pid=$!
wait "$watch_pid" || status=$?
watch_pid=
if [[ $status == 0 ]]; then
    "$MFPRC_BIN/mfprc" export "$run_id" --coordinator "$url" --token-file "$token_file" --out "$state/results-run-$run_id" || status=$?
    echo "results in $state/results-run-$run_id"
fi

stop_all
exit "$status"
