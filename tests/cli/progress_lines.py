#!/usr/bin/env python3
"""A training's progress on a terminal and in a file (train/loop/training_run.h): on a
pseudo-terminal the batch line redraws itself, so the lines that stay are the epochs'; with
stdout redirected to a file every batch has its line.

    progress_lines.py MOGRAD DATASET WORKDIR
"""
import os
import pty
import re
import subprocess
import sys

mograd, data, work = sys.argv[1:4]
epochs, batches = 2, 3
train = [mograd, "--threads", "1", "train", "cleaner", "--data", data, "--hidden", "8", "--layers", "1",
         "--epochs", str(epochs), "--batches-per-epoch", str(batches), "--patience", "0"]

# Redirected: every batch line and every epoch line.
with open(os.path.join(work, "progress_file.txt"), "w") as out:
    subprocess.run(train + ["--out", os.path.join(work, "progress_file.h5")], stdout=out, check=True)
text = open(os.path.join(work, "progress_file.txt")).read()
batch_lines = [l for l in text.splitlines() if re.match(r"epoch \d+/\d+  batch \d+/\d+", l)]
epoch_lines = [l for l in text.splitlines() if re.match(r"epoch \d+/\d+  \d", l)]
assert "\r" not in text, "a file got terminal redraws"
assert len(batch_lines) == epochs * batches, (len(batch_lines), text)
assert len(epoch_lines) == epochs, (len(epoch_lines), text)

# On a terminal: the batch line is redrawn in place (carriage returns), never a line of its own.
captured = bytearray()


def read(fd):
    data = os.read(fd, 65536)
    captured.extend(data)
    return data


status = pty.spawn(train + ["--out", os.path.join(work, "progress_tty.h5")], read)
assert os.waitstatus_to_exitcode(status) == 0, captured.decode(errors="replace")
tty = captured.decode(errors="replace")
kept = [l.split("\r")[-1] for l in tty.replace("\r\n", "\n").split("\n")]
assert not [l for l in kept if re.match(r"epoch \d+/\d+  batch", l)], "a batch line stayed on the terminal: " + tty
assert len([l for l in kept if re.match(r"(\x1b\[K)?epoch \d+/\d+  \d", l)]) == epochs, repr(tty)
assert "\r\x1b[K" in tty, "no redraw on the terminal: " + repr(tty)
print(f"file: {len(batch_lines)} batch lines, {len(epoch_lines)} epoch lines; terminal: redrawn")
