#!/usr/bin/python3
"""Writes a dataset whose training split is one very long take (the first training sequence
of SOURCE tiled to FRAMES frames), its validation split SOURCE's first validation sequence.

Usage: long_take.py SOURCE OUT FRAMES

For tests of what a training's memory follows: the window, not the sequence.
"""
import sys

import h5py
import numpy as np

source, out, frames = sys.argv[1], sys.argv[2], int(sys.argv[3])
with h5py.File(source, "r") as src, h5py.File(out, "w") as dst:
    for key, value in src.attrs.items():
        dst.attrs[key] = value
    for name in ("channels", "rig"):
        if name in src:
            src.copy(name, dst)
    seqs = dst.create_group("sequences")
    names = list(src["sequences"])
    split = lambda s, want: "noisy" in src["sequences"][s] and src["sequences"][s].attrs.get("split") == want
    train, val = (next(s for s in names if split(s, want)) for want in ("train", "val"))
    s = src["sequences"][train]
    take = seqs.create_group("long_take")
    for key, value in s.attrs.items():
        take.attrs[key] = value
    take.attrs["fps"] = float(s.attrs["fps"]) if "fps" in s.attrs else 60.0
    for track in ("clean", "noisy"):
        x = s[track][()]
        take.create_dataset(track, data=np.tile(x, (frames // len(x) + 1, 1))[:frames])
    src["sequences"].copy(val, seqs)
