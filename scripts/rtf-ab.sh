#!/usr/bin/env bash
# Real-time factors of two simx-explore builds, run alternately so that
# both see the same machine load: rtf-ab.sh ROUNDS BIN_A BIN_B -- ARGS...
# Prints, per build, the median and every run's sim_time_s / wall_time_s.
set -euo pipefail
rounds=$1; a=$2; b=$3; shift 4
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
for _ in $(seq 1 "$rounds"); do
  for bin in "$a" "$b"; do
    rtf=$("$bin" "$@" --json --out "$out/run" 2>/dev/null | python3 -c \
      'import json,sys; s=json.load(sys.stdin); print(round(s["sim_time_s"]/s["wall_time_s"]))')
    echo "$bin $rtf"
  done
done | python3 -c '
import statistics, sys
runs = {}
for line in sys.stdin:
    name, rtf = line.split()
    runs.setdefault(name, []).append(int(rtf))
for name, v in runs.items():
    print(f"{name}: median {statistics.median(v)}, runs {v}")'
