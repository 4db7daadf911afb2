# Sourced by the shell tests that stream a take through a cleaner (tests/cli/clean_stream.sh,
# tests/live/live_e2e.sh). make_stream_take MOGRAD writes, in the current directory:
#   demo.h5   the demo corpus
#   model.h5  a cleaner trained for two batches: enough to change the numbers, in seconds
#             (32 units: two slices of 16 for --frame-threads 2)
#   take.csv  a 4 s take of the corpus at 60 fps (noisy track) as Live Link Face CSV, its
#             head and eye rotations (which export leaves 0) made to vary, with trailing
#             zeros the CSV writer never produces, so that pass-through shows
# and sets take_seq to the corpus sequence the take comes from.
source "$(dirname "${BASH_SOURCE[0]}")/demo_corpus.sh"
make_stream_take() {
  local mograd=$1
  demo_corpus "$mograd"
  "$mograd" train cleaner --data demo.h5 --out model.h5 --epochs 1 --batches-per-epoch 2 --layers 1 --hidden 32 \
    --quiet > /dev/null
  local seqs=($(demo_sequences 60 240))
  take_seq=${seqs[0]}
  "$mograd" export --in demo.h5 --seq "$take_seq" --out take_full_llf.csv --layout llf --noisy > /dev/null
  python3 - take_full_llf.csv take.csv <<'PY'
import sys
rows = [l.rstrip("\n").split(",") for l in open(sys.argv[1])][:241]
for r, row in enumerate(rows[1:]):
    for c in range(len(row) - 9, len(row)):
        row[c] = f"{0.001 * ((r * 7 + c) % 50) - 0.02:.5f}"
open(sys.argv[2], "w").write("".join(",".join(row) + "\n" for row in rows))
PY
}
