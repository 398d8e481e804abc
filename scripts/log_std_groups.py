#!/usr/bin/env python3
"""The policy's exploration noise per hand and action group, from a catch run's `model.safetensors`.

Usage: scripts/log_std_groups.py MODEL_SAFETENSORS...

Reads the state-independent `log_std` vector (52 entries, the action layout of `CatchEnv::apply_actions`: per hand
6 base wrench actions, then 20 joint targets; hand 0 is the thrower) of each file (a run's `policy/` or
`checkpoint/`) and prints one Markdown table row per file: the mean log σ of the thrower's base, the thrower's
fingers, the catcher's base and the catcher's fingers. A fresh policy has log σ = ln(init_std) everywhere
(ln 0.8 = -0.22 under the committed configs). Python 3 standard library only.
"""
import json
import struct
import sys

GROUPS = [("thrower base", 0, 6), ("thrower fingers", 6, 26), ("catcher base", 26, 32),
          ("catcher fingers", 32, 52)]


def log_std(path):
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    if "log_std" not in header:
        sys.exit(f"{path}: no tensor `log_std` (tensors: {', '.join(k for k in header if k != '__metadata__')})")
    t = header["log_std"]
    if t["dtype"] != "F32" or t["shape"] != [52]:
        sys.exit(f"{path}: `log_std` is {t['dtype']} {t['shape']}; expected F32 [52] (a catch task's policy)")
    start, end = t["data_offsets"]
    data = raw[8 + n + start:8 + n + end]
    return struct.unpack(f"<{len(data) // 4}f", data)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| file | " + " | ".join(g for g, _, _ in GROUPS) + " |")
    print("|---" * (len(GROUPS) + 1) + "|")
    for path in sys.argv[1:]:
        v = log_std(path)
        means = [sum(v[a:b]) / (b - a) for _, a, b in GROUPS]
        print(f"| {path} | " + " | ".join(f"{m:.2f}" for m in means) + " |")


if __name__ == "__main__":
    main()
