#!/usr/bin/env python3
"""Reads an MCAP file with the `mcap` package (an independent reader) and
compares it with what its writer said it wrote.

Usage: view-mcap-check.py FILE.mcap EXPECTED_JSON
EXPECTED_JSON: {"counts": {topic: n}, "start_ns": t0, "end_ns": t1}, as
view/examples/mcap-demo.rs prints it. Every message must be JSON and its
channel's schema a Foxglove one.
"""
import json
import sys
from collections import Counter

from mcap.reader import make_reader

import check_report


def main():
    path, expected = sys.argv[1], json.loads(sys.argv[2])
    counts, times, failures = Counter(), [], []
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] += 1
            times.append(message.log_time)
            if not schema.name.startswith("foxglove.") or channel.message_encoding != "json":
                failures.append(f"{channel.topic}: schema {schema.name}, encoding {channel.message_encoding}")
            json.loads(message.data)
    if dict(counts) != expected["counts"]:
        failures.append(f"counts {dict(counts)} != {expected['counts']}")
    span = (min(times), max(times)) if times else (None, None)
    if span != (expected["start_ns"], expected["end_ns"]):
        failures.append(f"time span {span} != {(expected['start_ns'], expected['end_ns'])}")
    stats = summary.statistics if summary else None
    if stats is None or stats.message_count != sum(counts.values()):
        failures.append(f"summary statistics {stats} disagree with {sum(counts.values())} messages")
    print(f"mcap: {sum(counts.values())} messages on {len(counts)} topics, log time {span[0]}..{span[1]} ns")
    check_report.finish("view-mcap-check", failures[:10], checks=1)


if __name__ == "__main__":
    main()
