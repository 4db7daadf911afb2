# Sourced by the shell tests that need the demo corpus and some of its sequences.
#   demo_corpus MOGRAD          writes demo.h5 (the demo preset, seed 1) and demo_info.jsonl
#                               (its `info --json`) in the current directory
#   demo_sequences FPS FRAMES   the ids of demo.h5's sequences at FPS (0: any rate) with at
#                               least FRAMES frames, one per line
demo_corpus() {
  "$1" synth --preset demo --out demo.h5 > /dev/null
  # Into a file, read whole afterwards: a reader that stopped at its first match could close
  # a pipe while `info` still writes, and pipefail would end the test without a word.
  "$1" info --json demo.h5 > demo_info.jsonl
}

demo_sequences() {
  python3 -c '
import json, sys
fps, frames = float(sys.argv[2]), int(sys.argv[3])
for r in (json.loads(l) for l in open(sys.argv[1])):
    if "sequence" in r and (fps == 0 or r.get("fps") == fps) and r.get("frames", 0) >= frames:
        print(r["sequence"])' demo_info.jsonl "$1" "$2"
}
