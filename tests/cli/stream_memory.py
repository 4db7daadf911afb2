#!/usr/bin/env python3
"""`mograd clean --stream` runs in constant memory: the peak RSS of streaming a long take is
that of streaming a short one (issue 10, item 7; docs/reliability.md, "Scale").

Usage: stream_memory.py MOGRAD WORK_DIR [--short-minutes M] [--long-minutes M] [--fps F]
                        [--layers L] [--hidden H] [--model M.h5] [--slack-mib S]

Streams a plain CSV (time, then the 34 channels: the demo corpus's noisy frames, cycled, with
time stamps at --fps) through `mograd clean --stream` for a short and a long take, each from
a pipe (the input is generated as it is sent, so no file of the long take is written), and
reads each run's peak RSS from the kernel (wait4's ru_maxrss, the same as VmHWM and
`/usr/bin/time -v`'s "Maximum resident set size"). Fails when the long run's peak exceeds
the short run's by more than the slack, or a run does not clean every row.

Why a slack at all: the peak is the binary, the libraries, the model and the packed weights,
plus a few pages whose first touch depends on timing (a pipe's buffers, the allocator's
arenas, stdio), so two runs of the same length differ by tens of kB. Memory that grew with the
take would grow without bound: a stream that kept its rows (~300 bytes each in and out) would
add ~20 MB over 10 minutes at 120 fps, and one that kept a float per value 10 MB; 2 MiB of
slack (the default) catches any of that and is not tripped by the noise.
"""
import argparse
import json
import os
import subprocess
import sys
import threading
import time


def run(cmd, **kw):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, **kw)


def stream(mograd, model, header, values, frames, fps):
    """Streams `frames` rows; returns (peak RSS in KiB, rows out, seconds)."""
    p = subprocess.Popen([mograd, "--threads", "1", "clean", "--model", model, "--stream"],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    rows_out = [0]

    def drain():
        while True:
            block = p.stdout.read(1 << 16)
            if not block:
                return
            rows_out[0] += block.count(b"\n")

    reader = threading.Thread(target=drain)
    reader.start()
    start = time.monotonic()
    p.stdin.write((header + "\n").encode())
    batch, n = 4096, len(values)
    for b in range(0, frames, batch):
        e = min(frames, b + batch)
        p.stdin.write("".join(f"{i / fps:.6f},{values[i % n]}\n" for i in range(b, e)).encode())
    p.stdin.close()
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    reader.join()
    seconds = time.monotonic() - start
    if p.returncode != 0:
        sys.exit(f"FAIL: mograd clean --stream exited with {p.returncode} on {frames} frames")
    return usage.ru_maxrss, rows_out[0] - 1, seconds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mograd")
    ap.add_argument("work")
    ap.add_argument("--short-minutes", type=float, default=1.0)
    ap.add_argument("--long-minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=120.0)
    ap.add_argument("--layers", type=int, default=2)
    ap.add_argument("--hidden", type=int, default=128)
    ap.add_argument("--model", help="a cleaner checkpoint (default: one trained for a batch here)")
    ap.add_argument("--slack-mib", type=float, default=2.0)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    os.chdir(a.work)

    run([a.mograd, "synth", "--preset", "demo", "--out", "demo.h5"])
    model = a.model
    if not model:
        # A thesis-sized network trained for one batch: its weights' values do not matter to
        # memory, its sizes do.
        model = "model.h5"
        run([a.mograd, "--threads", "1", "train", "cleaner", "--data", "demo.h5", "--out", model, "--epochs", "1",
             "--batches-per-epoch", "1", "--layers", str(a.layers), "--hidden", str(a.hidden), "--quiet"])
    info = [json.loads(l) for l in subprocess.run([a.mograd, "info", "--json", "demo.h5"], check=True,
                                                   capture_output=True, text=True).stdout.splitlines()]
    seq = max((r for r in info if "sequence" in r), key=lambda r: r.get("frames", 0))["sequence"]
    run([a.mograd, "export", "--in", "demo.h5", "--seq", seq, "--out", "take.csv", "--noisy"])
    lines = open("take.csv").read().splitlines()
    header = lines[0]
    values = [l.split(",", 1)[1] for l in lines[1:]]  # the channels, without the time

    results = []
    for minutes in (a.short_minutes, a.long_minutes):
        frames = int(round(minutes * 60 * a.fps))
        rss, rows, seconds = stream(a.mograd, model, header, values, frames, a.fps)
        if rows != frames:
            sys.exit(f"FAIL: {frames} frames in, {rows} rows out")
        print(f"{minutes:g} min at {a.fps:g} fps = {frames} frames: peak RSS {rss / 1024:.1f} MiB, {seconds:.1f} s "
              f"({seconds / frames * 1e6:.1f} us a frame, CSV included)")
        results.append(rss)
    growth = (results[1] - results[0]) / 1024
    print(f"growth {growth:+.2f} MiB (slack {a.slack_mib:g} MiB)")
    if growth > a.slack_mib:
        sys.exit(f"FAIL: the peak RSS grew by {growth:.2f} MiB with the length of the stream")


if __name__ == "__main__":
    main()
