#!/usr/bin/env python3
"""The README's planner comparison from simx-sweep results.

Reads every results-*.jsonl of the directories given (the results of
sweep/sweeps/planners.toml, planners-multi.toml and planners-families.toml)
and prints one Markdown table per frontier rule: a row per planner, a column
per shipped scene and per generated family (gen:office:1..10 are one
column), each cell the coverage range over its runs with, in brackets, the
runs at coverage >= 0.97; then the contacts summed over the row, the mean
simulated time and the mean distance driven. A last table gives, per rule
and planner over all its runs: runs at >= 0.97, median T90, mean path,
plans, failed plans, planning time per plan (mean of the runs' means, and
the largest) and contacts.

    python3 scripts/planner-table.py sweep/sweeps/planners-results \
        sweep/sweeps/planners-multi-results sweep/sweeps/planners-families-results
"""
import collections
import glob
import json
import statistics
import sys

PLANNERS = ["prm", "dxform", "dstar", "voronoi", "rrt", "bug2"]
COLUMNS = ["thesis_room", "trs_house", "maze", "empty_room", "multi_robot",
           "gen:office", "gen:maze", "gen:cluttered", "gen:spiral"]


def column(scene):
    """A generated scene's column is its family."""
    return scene.rsplit(":", 1)[0] if scene.startswith("gen:") else scene


def load(dirs):
    runs = collections.defaultdict(list)
    for d in dirs:
        for path in sorted(glob.glob(f"{d}/results-*.jsonl")):
            for line in open(path):
                r = json.loads(line)
                o = r["options"]
                runs[(o["frontier"], o["planner"], column(o["scene"]))].append(r["summary"])
    return runs


def cell(summaries):
    if not summaries:
        return "–"
    cov = [s["coverage"] for s in summaries]
    lo, hi = f"{min(cov):.3f}", f"{max(cov):.3f}"
    span = lo if lo == hi else f"{lo}–{hi}"
    ok = sum(c >= 0.97 for c in cov)
    return f"{span} ({ok}/{len(cov)})"


def table(runs, frontier):
    heads = " | ".join(f"`{c}`" for c in COLUMNS)
    print(f"| `--frontier {frontier}` | {heads} | contacts | mean sim time, s | mean path, m |")
    print("|---|" + "--:|" * (len(COLUMNS) + 3))
    for p in PLANNERS:
        row = [runs[(frontier, p, c)] for c in COLUMNS]
        every = [s for r in row for s in r]
        if not every:
            continue
        contacts = sum(s["collisions"] for s in every)
        sim = statistics.mean(s["sim_time_s"] for s in every)
        path = statistics.mean(s["path_length_m"] for s in every)
        cells = " | ".join(cell(r) for r in row)
        print(f"| {p} | {cells} | {contacts} | {sim:.0f} | {path:.1f} |")
    print()


def median_or_dash(values):
    values = [v for v in values if v is not None]
    return f"{statistics.median(values):.0f}" if values else "–"


def planning(runs):
    print("| rule | planner | runs at ≥ 0.97 | median t90, s | mean path, m | plans | failed plans "
          "| plan time, mean ms | plan time, max ms | contacts |")
    print("|---|---|" + "--:|" * 8)
    for frontier in ["grid", "thesis"]:
        for p in PLANNERS:
            every = [s for c in COLUMNS for s in runs[(frontier, p, c)]]
            if not every:
                continue
            ok = sum(s["coverage"] >= 0.97 for s in every)
            t90 = median_or_dash(s["t90_s"] for s in every)
            path = statistics.mean(s["path_length_m"] for s in every)
            plans = sum(s["plans"] for s in every)
            failed = sum(s["plan_failures"] for s in every)
            mean_ms = statistics.mean(s["plan_time_mean_ms"] for s in every)
            max_ms = max(s["plan_time_max_ms"] for s in every)
            contacts = sum(s["collisions"] for s in every)
            print(f"| {frontier} | {p} | {ok}/{len(every)} | {t90} | {path:.1f} | {plans} | {failed} "
                  f"| {mean_ms:.2f} | {max_ms:.1f} | {contacts} |")
    print()


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    runs = load(sys.argv[1:])
    for frontier in ["grid", "thesis"]:
        table(runs, frontier)
    planning(runs)


if __name__ == "__main__":
    main()
