"""The ending every view-check script shares: its failures, one line of
checks passed and failed, and exit code 1 on any failure.

The scripts run as `python3 scripts/NAME.py`, so this directory is on
`sys.path` and `import check_report` finds this file.
"""
import sys


def finish(name, failures, checks):
    """Prints each failure, then `NAME: P passed, F failed` out of `checks`
    checks (a check that failed in several ways counts once), and exits."""
    for f in failures:
        print("FAIL:", f)
    failed = min(len(failures), checks)
    print(f"{name}: {checks - failed} passed, {failed} failed")
    sys.exit(1 if failures else 0)
