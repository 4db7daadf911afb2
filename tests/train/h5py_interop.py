#!/usr/bin/python3
"""h5py interop for mograd sequence datasets (the format in train/data/sequence.h).

  h5py_interop.py write PATH   writes the interop dataset with h5py (read back by the
                               C++ test H5pyInterop.ReadsPythonFile)
  h5py_interop.py check PATH   asserts that a file mograd wrote (H5pyInterop.WritesFileForPython)
                               holds the same dataset; exits non-zero with a message otherwise

The expected contents are those of interop_dataset() in tests/train/test_dataset_io.cpp.
"""
import sys

import h5py
import numpy as np

CHANNELS = ["jawOpen", "mouthClose", "eyeBlinkLeft"]
NEUTRAL = (0.5 * np.arange(12, dtype=np.float32)).reshape(4, 3)
DELTAS = (np.float32(0.01) * np.arange(36, dtype=np.float32)).reshape(3, 4, 3)
DISTANCES = [("lipGap", 0, 1, "y", "loss"), ("jawDrop", 2, 3, "z", "control")]


def s1():
    i = np.arange(6, dtype=np.float32)[:, None]
    c = np.arange(3, dtype=np.float32)[None, :]
    clean = (np.float32(0.1) * i + c).astype(np.float32)
    return dict(clean=clean, noisy=(clean + np.float32(0.01)).astype(np.float32),
                time=np.array([0.0, 0.03, 0.07, 0.1, 0.14, 0.2], dtype=np.float64),
                visemes=np.array([0, 1, 1, 2, 2, 3], dtype=np.int8),
                attrs=dict(subject="s1", split="train", group="speech", fps=30.0))


def s2():
    i = np.arange(4)[:, None]
    c = np.arange(3)[None, :]
    return dict(clean=(-(i * c)).astype(np.float32),
                attrs=dict(subject="s2", split="test", group="performance", fps=25.0))


SEQUENCES = {"s1_take1": s1(), "s2_take1": s2()}


def write(path):
    with h5py.File(path, "w") as f:
        # Fixed-length (numpy bytes) strings here and in axis, variable-length (str) elsewhere:
        # h5py users write both, mograd reads both.
        f.attrs["format"] = np.bytes_(b"mograd.sequences")
        f.attrs["version"] = 1
        f.create_dataset("channels", data=CHANNELS, dtype=h5py.string_dtype())
        f["rig/neutral"] = NEUTRAL
        f["rig/deltas"] = DELTAS
        d = f.create_group("rig/distances")
        d.create_dataset("name", data=[r[0] for r in DISTANCES], dtype=h5py.string_dtype())
        d["vertex_a"] = np.array([r[1] for r in DISTANCES], dtype=np.int64)
        d["vertex_b"] = np.array([r[2] for r in DISTANCES], dtype=np.int64)
        d["axis"] = np.array([r[3].encode() for r in DISTANCES], dtype="S1")
        d.create_dataset("role", data=[r[4] for r in DISTANCES], dtype=h5py.string_dtype())
        for sid, s in SEQUENCES.items():
            g = f.create_group("sequences/" + sid)
            for key in ("clean", "noisy", "time", "visemes"):
                if key in s:
                    g[key] = s[key]
            for k, v in s["attrs"].items():
                g.attrs[k] = v


class Mismatch(Exception):
    pass


def expect(cond, what):
    if not cond:
        raise Mismatch(what)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check(path):
    with h5py.File(path, "r") as f:
        expect(text(f.attrs.get("format")) == "mograd.sequences", "/: attribute format: got %r" % f.attrs.get("format"))
        expect(int(f.attrs.get("version", -1)) == 1, "/: attribute version: got %r" % f.attrs.get("version"))
        expect(f["channels"].asstr()[()].tolist() == CHANNELS, "/channels: got %r" % f["channels"][()])
        expect(f["rig/neutral"].dtype == np.float32 and np.array_equal(f["rig/neutral"][()], NEUTRAL), "/rig/neutral differs")
        expect(f["rig/deltas"].dtype == np.float32 and np.array_equal(f["rig/deltas"][()], DELTAS), "/rig/deltas differs")
        d = f["rig/distances"]
        rows = list(zip(d["name"].asstr()[()], d["vertex_a"][()].tolist(), d["vertex_b"][()].tolist(),
                        d["axis"].asstr()[()], d["role"].asstr()[()]))
        expect(rows == DISTANCES, "/rig/distances: got %r" % rows)
        expect(sorted(f["sequences"].keys()) == sorted(SEQUENCES), "/sequences: got %r" % list(f["sequences"].keys()))
        for sid, s in SEQUENCES.items():
            g = f["sequences/" + sid]
            for key in ("clean", "noisy", "time", "visemes"):
                where = "/sequences/%s/%s" % (sid, key)
                if key not in s:
                    expect(key not in g, where + ": should be absent")
                    continue
                expect(key in g, where + ": missing")
                got = g[key][()]
                expect(got.dtype == s[key].dtype, "%s: dtype %s, expected %s" % (where, got.dtype, s[key].dtype))
                expect(got.shape == s[key].shape, "%s: shape %s, expected %s" % (where, got.shape, s[key].shape))
                expect(np.array_equal(got, s[key]), "%s: values differ:\n%r\nexpected\n%r" % (where, got, s[key]))
            for k, v in s["attrs"].items():
                got = g.attrs.get(k)
                ok = (float(got) == v) if isinstance(v, float) else (text(got) == v)
                expect(got is not None and ok, "/sequences/%s: attribute %s: got %r, expected %r" % (sid, k, got, v))


def main(argv):
    if len(argv) != 3 or argv[1] not in ("write", "check"):
        print(__doc__, file=sys.stderr)
        return 2
    try:
        (write if argv[1] == "write" else check)(argv[2])
    except (Mismatch, KeyError, OSError) as e:
        print("h5py_interop: %s: %s" % (argv[2], e), file=sys.stderr)
        return 1
    print("h5py_interop: %s %s: ok" % (argv[1], argv[2]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
