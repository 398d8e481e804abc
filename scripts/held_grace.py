#!/usr/bin/env python3
"""Held catches with a grace on the last contact, from `ltc-bench eval ... --episodes-csv FILE` rows of a catch task.

Usage: scripts/held_grace.py EPISODES_CSV [MIN_FLIGHT_STEPS]

`success_caught` counts an episode only when the object touches the catcher (and not the thrower) at its last
step. For the episodes that reach the return threshold and run to the time limit but touch neither hand at the
end, this prints how many control steps before the end the catcher last touched the object
(`steps_since_catcher`), and the held-catch rate with a grace of G steps: the catcher touched the object within
the last G steps (G = 1 is `success_caught` itself, which is checked against the file's column). MIN_FLIGHT_STEPS
is `env.catch.success.min_flight_steps` of the run (default 3). Python 3 standard library only.
"""
import collections
import csv
import sys


def flag(row, col):
    return float(row[col]) == 1.0


def held(row, grace, min_flight):
    return (
        flag(row, "success_return")
        and not flag(row, "terminated")
        and float(row["flight_steps"]) >= min_flight
        and not flag(row, "touch_thrower")
        and flag(row, "catcher_touched")
        and float(row["steps_since_catcher"]) < grace
    )


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    path = sys.argv[1]
    min_flight = int(sys.argv[2]) if len(sys.argv) == 3 else 3
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no episodes")
    for col in ("success_return", "success_caught", "flight_steps", "touch_thrower", "touch_catcher",
                "catcher_touched", "steps_since_catcher", "terminated"):
        if col not in rows[0]:
            sys.exit(f"{path}: no column {col!r} (written by a binary from before 5b5278a?)")
    strict = [held(r, 1, min_flight) for r in rows]
    column = [flag(r, "success_caught") for r in rows]
    if strict != column:
        sys.exit(f"{path}: a grace of 1 step does not give the file's success_caught (MIN_FLIGHT_STEPS?)")
    at_limit = [r for r in rows if flag(r, "success_return") and not flag(r, "terminated")]
    neither = [r for r in at_limit if not flag(r, "touch_thrower") and not flag(r, "touch_catcher")]
    since = collections.Counter(
        int(float(r["steps_since_catcher"])) if flag(r, "catcher_touched") else None for r in neither
    )
    n = len(rows)
    print(f"{path}: {n} episodes, {len(at_limit)} at the threshold and the time limit, "
          f"{len(neither)} of them touching neither hand at the end")
    print("  steps since the catcher touched them: "
          + ", ".join(f"{'never' if k is None else k}: {v}" for k, v in sorted(since.items(), key=lambda x: (x[0] is None, x[0]))))
    for grace in (1, 2, 3):
        rate = 100.0 * sum(held(r, grace, min_flight) for r in rows) / n
        print(f"  held catches with a grace of {grace} step{'s' if grace > 1 else ''}: {rate:.1f} %")


if __name__ == "__main__":
    main()
