#!/usr/bin/python3
"""mograd edit does what it says (issue 20, item 1): for every control and every alias, an
edit over frames 40-119 that moves its controls by a fifth of their range in the take, down
(`target-x`, in cm) and up (`target+x`), and the README's mouth_corners ×1.3, measured back on
the output through the model's rig, lands
within 10 % of its targets (or 0.02 cm of a target near 0) on those frames; the controls the
edit did not touch stay where the input had them (within 10 % or 0.1 cm) there; and every
frame outside 32-127 (the range and its 8-frame blends) is the input's own.

    edit_holds_controls.py MOGRAD MODEL.h5 DATA.h5 WORKDIR [--no-control-fit]

With --no-control-fit (the system's output alone) it is expected to fail: run so, it exits 0
only when some edit misses, which is how the test shows that the fit is what holds them.
"""
import csv
import os
import subprocess
import sys

mograd, model, data, work = sys.argv[1:5]
no_fit = "--no-control-fit" in sys.argv[5:]
TARGETS = ["mouth_open", "mouth_width", "mouth_corners", "eyelids", "lips_forward", "brows", "inner_lip_vertical",
           "inner_lip_horizontal", "eyelid_right", "eyelid_left", "upper_lip_to_corner_right",
           "upper_lip_to_corner_left", "nose_bridge_to_upper_lip", "chin_to_lower_lip", "brow_inner_right",
           "brow_outer_right", "brow_inner_left", "brow_outer_left"]
FIRST, END, BLEND = 40, 120, 8
SHARE = 0.2  # of a control's range over the take: an edit a face can make

def run(*args):
    subprocess.run([mograd, *args], check=True, stdout=subprocess.DEVNULL)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def path(name):
    return os.path.join(work, name)


os.makedirs(work, exist_ok=True)
run("export", "--in", data, "--seq", "speech_s04_003", "--out", path("take.csv"))
run("edit", "--model", model, "--in", path("take.csv"), "--controls-out", path("base.csv"), "--out", path("same.csv"))
base, take = rows(path("base.csv")), rows(path("take.csv"))


def members(target):
    """The controls an edit of `target` moves (itself, or an alias's)."""
    run("edit", "--model", model, "--in", path("take.csv"), "--controls", f"{target}+0.001", "--controls-out",
        path("probe.csv"), "--out", path("probe_out.csv"))
    probe = rows(path("probe.csv"))
    return [c for c in probe[0] if c != "frame" and probe[0][c] != base[0][c]]


EDITS = [f"mouth_corners*1.3@{FIRST}:{END}"]
for target in TARGETS:
    step = SHARE * min(max(float(r[c]) for r in base) - min(float(r[c]) for r in base) for c in members(target))
    EDITS += [f"{target}-{step:.4f}@{FIRST}:{END}", f"{target}+{step:.4f}@{FIRST}:{END}"]
misses = []
for target in EDITS:
    extra = ["--no-control-fit"] if no_fit else []
    run("edit", "--model", model, "--in", path("take.csv"), "--controls", target,
        "--controls-out", path("want.csv"), "--out", path("edited.csv"), *extra)
    run("edit", "--model", model, "--in", path("edited.csv"), "--controls-out", path("got.csv"), "--out",
        path("again.csv"))
    want, got, edited = rows(path("want.csv")), rows(path("got.csv")), rows(path("edited.csv"))
    names = [c for c in want[0] if c != "frame"]
    changed = [c for c in names if any(w[c] != b[c] for w, b in zip(want, base))]
    if not changed:
        misses.append(f"{target}: the edit changed no control")
    for c in names:
        tolerance = (0.1, 0.02) if c in changed else (0.1, 0.1)
        for t in range(FIRST, END):
            w, g = float(want[t][c]), float(got[t][c])
            if abs(g - w) > max(tolerance[0] * abs(w), tolerance[1]):
                misses.append(f"{target}: {c} at frame {t} measures {g:.4f}, asked {w:.4f}")
                break
    for t in list(range(0, FIRST - BLEND)) + list(range(END + BLEND, len(take))):
        if edited[t] != take[t]:
            misses.append(f"{target}: frame {t}, outside the edit and its blend, differs from the input")
            break
    if no_fit and misses:
        break  # one miss shows what the test needs to show (and saves the sanitizer build's time)
for m in misses:
    print(m)
if no_fit:
    print("without the fit:", "some edits miss (as expected)" if misses else "every edit holds (the test cannot fail)")
    sys.exit(0 if misses else 1)
print(f"{len(EDITS)} edits, {len(misses)} misses")
sys.exit(1 if misses else 0)
