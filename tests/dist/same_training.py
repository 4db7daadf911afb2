#!/usr/bin/env python3
"""Two trainings gave the same bits: same_training.py A.h5 B.h5 compares the checkpoints'
weights, optimizer state, generator state, epoch and step exactly, and their logs
(M.log.csv for M.h5 and M.last.h5) on every column but the wall time (seconds). Exits 1 naming the first difference.
same_training.py --model A.h5 B.h5 compares the datasets alone: for a finished model (mograd
train regressor's M.h5), which has no log, epoch or step."""
import csv
import sys

import h5py
import numpy as np


def datasets(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def log_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("seconds", None)
    return rows


def log_path(checkpoint):
    """M.h5 and M.last.h5 -> M.log.csv (train/loop/training_run.h)."""
    for ext in (".last.h5", ".h5"):
        if checkpoint.endswith(ext):
            return checkpoint[: -len(ext)] + ".log.csv"
    sys.exit(f"{checkpoint}: not a checkpoint's name (M.h5 or M.last.h5)")


def main(a, b, model_only=False):
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        da, db = datasets(fa), datasets(fb)
        if sorted(da) != sorted(db):
            sys.exit(f"{a} and {b} hold different datasets: {sorted(set(da) ^ set(db))}")
        for name in sorted(da):
            x, y = np.asarray(da[name]), np.asarray(db[name])
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                sys.exit(f"/{name} differs between {a} and {b}")
        if model_only:
            print(f"{a} and {b}: the same bits ({len(da)} datasets)")
            return
        for key in ("epoch", "step"):
            if fa.attrs[key] != fb.attrs[key]:
                sys.exit(f"attribute {key} differs: {fa.attrs[key]} against {fb.attrs[key]}")
    la, lb = (log_path(p) for p in (a, b))
    ra, rb = log_rows(la), log_rows(lb)
    if ra != rb:
        sys.exit(f"{la} and {lb} differ besides the seconds:\n{ra}\n{rb}")
    print(f"{a} and {b}: the same bits ({len(da)} datasets, {len(ra)} log rows)")


if __name__ == "__main__":
    args = sys.argv[1:]
    model_only = args[:1] == ["--model"]
    if model_only:
        args = args[1:]
    if len(args) != 2:
        sys.exit("usage: same_training.py [--model] A.h5 B.h5")
    main(args[0], args[1], model_only)
