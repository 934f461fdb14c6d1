#!/usr/bin/env python3
"""Reads the MCAP file of a real exploration (`simx-explore --mcap`) with
the `mcap` package and checks it against the run's summary.json.

Usage: view-mcap-explore.py FILE.mcap SUMMARY.json

The server logs every robot's /tf, /<robot>/pose and /<robot>/scan once
every 0.1 s of simulated time (every round(0.1 / dt) steps), the scene
once at t = 0, and each map picture the explorer sends (after every plan,
and while scanning) as /<robot>/map and /<robot>/path. So, with
dt = sim_time_s / steps: per robot steps // k poses and scans, len(robots)
times that many transforms, at least `plans` maps (as many paths), and log
times from 0 to within one interval of steps × dt.
"""
import json
import sys
from collections import Counter

from mcap.reader import make_reader

import check_report


def main():
    path, summary = sys.argv[1], json.load(open(sys.argv[2]))
    steps, sim_time = summary["steps"], summary["sim_time_s"]
    dt = sim_time / steps
    every = max(1, round(0.1 / dt))
    frames = steps // every
    counts, times = Counter(), []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            counts[channel.topic] += 1
            times.append(message.log_time)
            json.loads(message.data)
    failures = []
    robots = [r["robot"] for r in summary["robots"]]
    expect = {"/scene": 1, "/tf": frames * len(robots)}
    for r in robots:
        expect[f"/{r}/pose"] = frames
        expect[f"/{r}/scan"] = frames
    for topic, n in expect.items():
        if counts[topic] != n:
            failures.append(f"{topic}: {counts[topic]} messages, expected {n}")
    for r in summary["robots"]:
        maps, paths = counts[f"/{r['robot']}/map"], counts[f"/{r['robot']}/path"]
        if maps < r["plans"] or maps != paths:
            failures.append(f"/{r['robot']}/map: {maps} maps and {paths} paths for {r['plans']} plans")
    start, end = min(times) / 1e9, max(times) / 1e9
    if start != 0 or not (sim_time - every * dt - 1e-6 <= end <= sim_time + 1e-6):
        failures.append(f"log time {start}..{end} s for a run of {steps} steps x {dt} s = {sim_time} s")
    print(f"mcap of an exploration: {sum(counts.values())} messages, {dict(counts)}, "
          f"log time {start}..{end} s; the run: {steps} steps x {dt:g} s = {sim_time:g} s")
    check_report.finish("view-mcap-explore", failures, checks=1)


if __name__ == "__main__":
    main()
