#!/usr/bin/env python3
"""Where the catcher met the object, from `ltc-bench eval ... --episodes-csv FILE` rows of a catch task.

Usage: scripts/catch_meeting.py EPISODES_CSV THRESHOLD

Prints, over the episodes whose return reached THRESHOLD (the paper's success) and over all episodes: how many the
catcher touched, and the median and quartiles of `catch_travel` (the object's distance from its start when the
catcher first touched it) and `catch_goal_dist` (its distance from the goal then); then how the episodes ended
(`reset_cause`: the time limit or the reset rule that fired). Python 3 standard library only.
"""
import collections
import csv
import statistics
import sys

# ResetCause::code in ltc-envs/src/catch/reset.rs; 0: no rule fired (the time limit).
CAUSES = ["time_limit", "object_low", "object_high", "object_sideways", "object_out_of_range_y",
          "thrower_drift", "catcher_drift", "low_near_goal"]


def quartiles(xs):
    if len(xs) < 2:
        return xs * 3 if xs else [float("nan")] * 3
    q = statistics.quantiles(xs, n=4, method="inclusive")
    return [q[0], statistics.median(xs), q[2]]


def summary(rows, label):
    met = [r for r in rows if float(r["catcher_touched"]) == 1.0]
    travel = [float(r["catch_travel"]) for r in met]
    goal = [float(r["catch_goal_dist"]) for r in met]
    t, g = quartiles(travel), quartiles(goal)
    print(
        f"{label}: {len(rows)} episodes, catcher touched {len(met)}; "
        f"catch_travel median {t[1]:.3f} m (quartiles {t[0]:.3f}-{t[2]:.3f}), "
        f"catch_goal_dist median {g[1]:.3f} m (quartiles {g[0]:.3f}-{g[2]:.3f})"
    )


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    path, threshold = sys.argv[1], float(sys.argv[2])
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for col in ("return", "catcher_touched", "catch_travel", "catch_goal_dist", "reset_cause"):
        if rows and col not in rows[0]:
            sys.exit(f"{path}: no column {col!r} (written by a binary from before c1d1b6f?)")
    summary([r for r in rows if float(r["return"]) >= threshold], f"return >= {threshold:g}")
    summary(rows, "all")
    ends = collections.Counter(CAUSES[int(float(r["reset_cause"]))] for r in rows)
    print("ended by: " + ", ".join(f"{name} {n}" for name, n in ends.most_common()))


if __name__ == "__main__":
    main()
