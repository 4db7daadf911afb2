#!/usr/bin/env python3
"""Two `mograd repro` directories hold the same results: same_repro.py A B compares every
JSON row the steps printed (DIR/logs/NN_word.txt, the evaluations' tables), field by field
but for wall times and rates. Exits 1 naming the first difference."""
import glob
import json
import os
import sys

TIMING = ("seconds", "per_s", "time")


def rows(directory):
    out = {}
    for path in sorted(glob.glob(os.path.join(directory, "logs", "*.txt"))):
        found = []
        for line in open(path):
            if line.startswith("{"):
                row = json.loads(line)
                found.append({k: v for k, v in row.items() if not any(t in k for t in TIMING)})
        out[os.path.basename(path)] = found
    return out


def main(a, b):
    ra, rb = rows(a), rows(b)
    if sorted(ra) != sorted(rb):
        sys.exit(f"{a} and {b} ran different steps: {sorted(set(ra) ^ set(rb))}")
    total = 0
    for name in sorted(ra):
        if ra[name] != rb[name]:
            for x, y in zip(ra[name], rb[name]):
                if x != y:
                    sys.exit(f"logs/{name}: {x} against {y}")
            sys.exit(f"logs/{name}: {len(ra[name])} rows against {len(rb[name])}")
        total += len(ra[name])
    if total == 0:
        sys.exit(f"{a}: no result rows at all")
    print(f"{a} and {b}: the same {total} result rows in {len(ra)} step logs")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: same_repro.py DIR_A DIR_B")
    main(sys.argv[1], sys.argv[2])
