#!/usr/bin/env bash
# simx-sweep on a real Slurm: a one-machine cluster (Debian's slurm-wlm and
# munge, daemons started by hand, no systemd, no cgroups), a sweep of 40
# explorations submitted as a job array of 4 tasks with the merge job after
# it, and the merged tables checked byte for byte against the same sweep run
# locally without shards; then the same with one array task cancelled in the
# middle of its runs and submitted again. Run as root (a CI runner):
#   scripts/slurm-test.sh
# It installs what is missing, builds simx-explore and simx-sweep
# (CARGO_TARGET_DIR is honoured), stops the daemons it started even when a
# check fails, and ends with "slurm-test: N passed, M failed".
# KEEP=1 keeps its working directory (printed) for a look afterwards.
set -uo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
. "$ROOT/scripts/slurm/cluster.sh"

PASSED=0; FAILED=0
pass() { PASSED=$((PASSED + 1)); echo "ok   $*"; }
fail() { FAILED=$((FAILED + 1)); echo "FAIL $*"; }
check() { local what=$1; shift; if "$@"; then pass "$what"; else fail "$what"; fi; }
finish() {
  echo "slurm-test: $PASSED passed, $FAILED failed"
  [ "$FAILED" -eq 0 ] && [ "$PASSED" -gt 0 ]
  exit $?
}

[ "$(id -u)" -eq 0 ] || { fail "must run as root (it installs packages and starts daemons)"; finish; }

WORK=$(mktemp -d /tmp/simx-slurm-test.XXXXXX)
NAMES=""
cleanup() {
  # Our jobs first (by name), then our daemons (by PID).
  if [ -n "${SLURM_CONF:-}" ]; then
    for n in $NAMES; do scancel --name="$n" 2>/dev/null || true; scancel --name="$n-merge" 2>/dev/null || true; done
    for _ in $(seq 50); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  slurm_stop
  if [ "${KEEP:-0}" = 1 ]; then echo "kept $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT

T0=$(date +%s)
log() { printf '[%4ss] %s\n' "$(( $(date +%s) - T0 ))" "$*"; }

# ---------------------------------------------------------------- build
log "building simx-explore and simx-sweep"
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
if ! (cd "$ROOT" && cargo build --release -q --bin simx-explore --bin simx-sweep); then
  fail "cargo build"; finish
fi
BIN=$WORK/bin
mkdir -p "$BIN"
cp "$TARGET/release/simx-explore" "$TARGET/release/simx-sweep" "$BIN/"
SWEEP_BIN=$BIN/simx-sweep
EXPLORE=$BIN/simx-explore
SWEEP_FILE=$WORK/sweep.toml
cp "$ROOT/scripts/slurm/sweep.toml" "$SWEEP_FILE"
RUNS=$("$SWEEP_BIN" list "$SWEEP_FILE" | wc -l)
check "the sweep has at least 40 runs ($RUNS)" test "$RUNS" -ge 40

# ---------------------------------------------------------------- cluster
log "installing and starting slurm"
if ! slurm_install; then fail "installing slurm-wlm and munge"; finish; fi
if ! slurm_start "$WORK/slurm"; then fail "starting munged, slurmctld and slurmd"; finish; fi
pass "cluster up ($(sinfo -h -o '%N %c CPUs %t'))"

# ---------------------------------------------------------------- local reference
log "the same sweep locally, without shards"
if "$SWEEP_BIN" run "$SWEEP_FILE" --results "$WORK/local" --explore "$EXPLORE" --jobs 2 --quiet \
   && "$SWEEP_BIN" merge "$WORK/local"; then
  pass "local run and merge"
else
  fail "local run and merge"; finish
fi

# job_state ID: the job's state (an array's tasks: one state per line).
job_state() { scontrol show job "$1" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }
# wait_job ID SECONDS: wait until no task of job ID is pending or running.
wait_job() {
  local end=$(( $(date +%s) + $2 ))
  while [ "$(date +%s)" -lt "$end" ]; do
    if ! job_state "$1" | grep -qE 'PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED'; then return 0; fi
    sleep 0.5
  done
  return 1
}
same_tables() {
  local f ok=0
  for f in table.md table.csv runs.csv coverage.png box-coverage.png; do
    if ! cmp -s "$WORK/local/merged/$f" "$1/merged/$f"; then echo "  $f differs"; ok=1; fi
  done
  return $ok
}
# ok_lines DIR: result lines with status ok, over every shard's file.
ok_lines() { cat "$1"/results-*.jsonl 2>/dev/null | grep -c '"status":"ok"'; }
# all_completed ID: every task of job ID has completed.
all_completed() { local s; s=$(job_state "$1"); [ -n "$s" ] && ! grep -qv '^COMPLETED$' <<<"$s"; }
# line_count FILE: its lines, 0 when it is not there yet.
line_count() { local n; n=$(grep -c . "$1" 2>/dev/null); echo "${n:-0}"; }
# ends_with_newline FILE
ends_with_newline() { [ "$(tail -c1 "$1" | od -An -tx1 | tr -d ' ')" = 0a ]; }
depends_on() { scontrol show job "$1" -o | grep -q "Dependency=afterok:$2"; }
submit() { # submit DIR [TASKS]: prints "ARRAY MERGE"
  local out
  out=$(TASKS=${2:-} bash "$1/sweep.sbatch" | sed -n 's/^array=\([0-9]*\) merge=\([0-9]*\)$/\1 \2/p')
  echo "$out"
}
write_script() { # write_script DIR
  mkdir -p "$1"
  "$SWEEP_BIN" slurm "$SWEEP_FILE" --array-size 4 --cpus-per-task 1 --results "$1" \
    --explore "$EXPLORE" -o "$1/sweep.sbatch"
  NAMES="$NAMES $(sed -n "s/^NAME='\(.*\)'$/\1/p" "$1/sweep.sbatch")"
}

# ---------------------------------------------------------------- A: array + merge
log "A: a job array of 4 tasks and the merge after it"
A=$WORK/a
write_script "$A"
read -r ARRAY MERGE <<<"$(submit "$A")"
if [ -z "${MERGE:-}" ]; then fail "A: sbatch"; finish; fi
log "A: array $ARRAY, merge $MERGE"
check "A: the merge job waits for the array (afterok)" depends_on "$MERGE" "$ARRAY"
if wait_job "$MERGE" 300; then
  check "A: every array task completed" all_completed "$ARRAY"
  check "A: the merge job completed" test "$(job_state "$MERGE")" = COMPLETED
  check "A: 4 results files, one per task" test "$(ls "$A"/results-*-of-4.jsonl | wc -l)" -eq 4
  check "A: $RUNS runs, each once" test "$(ok_lines "$A")" -eq "$RUNS"
  check "A: merged tables and plots identical to the local ones" same_tables "$A"
else
  fail "A: the array and merge did not finish within 300 s"; squeue
fi

# ---------------------------------------------------------------- B: cancel + resubmit
log "B: the same, with task 1 cancelled mid-run and submitted again"
B=$WORK/b
write_script "$B"
read -r ARRAY MERGE <<<"$(submit "$B")"
SHARD1=$B/results-1-of-4.jsonl
cancelled_mid_run=0
end=$(( $(date +%s) + 120 ))
while [ "$(date +%s)" -lt "$end" ]; do
  n=$(line_count "$SHARD1")
  if [ "$n" -ge 2 ] && [ "$(job_state "${ARRAY}_1")" = RUNNING ]; then
    scancel "${ARRAY}_1"; cancelled_mid_run=1; break
  fi
  sleep 0.1
done
check "B: task 1 cancelled after its 2nd run" test "$cancelled_mid_run" -eq 1
wait_job "${ARRAY}" 300 || fail "B: the rest of the array did not finish"
AFTER_CANCEL=$(line_count "$SHARD1")
check "B: task 1 was stopped mid-way ($AFTER_CANCEL of 10 runs written)" test "$AFTER_CANCEL" -lt 10
check "B: task 1 is CANCELLED" test "$(job_state "${ARRAY}_1")" = CANCELLED
check "B: the cancelled task left no partial line" ends_with_newline "$SHARD1"
# The first merge depends on an array that will never be ok: Slurm drops it.
wait_job "$MERGE" 60
check "B: the first merge did not run (its array failed)" test "$(job_state "$MERGE")" != COMPLETED
read -r ARRAY2 MERGE2 <<<"$(submit "$B" 1)"
log "B: task 1 again as array $ARRAY2, merge $MERGE2"
if wait_job "$MERGE2" 300; then
  check "B: the resubmitted task completed" all_completed "$ARRAY2"
  check "B: the second merge completed" test "$(job_state "$MERGE2")" = COMPLETED
  check "B: $RUNS runs, each once (nothing lost, nothing twice)" test "$(ok_lines "$B")" -eq "$RUNS"
  check "B: the resubmitted task skipped the $AFTER_CANCEL runs done" \
    grep -q "$AFTER_CANCEL done before, $((10 - AFTER_CANCEL)) done now" "$B"/slurm/shard-1-"$ARRAY2".out
  check "B: merged tables and plots identical to the local ones" same_tables "$B"
else
  fail "B: the resubmitted task and merge did not finish within 300 s"; squeue
fi

log "done"
finish
