#!/bin/bash
# `mograd clean --stream` as a live filter, checked from the outside:
#   - streaming a whole CSV gives the whole-file `mograd clean` output, byte for byte
#     (Live Link Face and plain), at 1 and 2 threads a frame, and a dataset cleans too;
#   - the columns the model does not know come out byte-identical, its channels changed,
#     inside [0, 1] unless --raw;
#   - each row is written and flushed as it arrives (read through FIFOs before the last
#     input row is sent);
#   - bad input stops with one error line naming stdin, the line and the column, non-zero,
#     after the rows already written; a missing channel is named.
# Usage: clean_stream.sh MOGRAD WORK_DIR CSV_FIXTURES_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
mograd=$1 work=$2 fixtures=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

source "$here/../support/stream_take.sh"  # make_stream_take
make_stream_take "$mograd"
clean() { "$mograd" clean --model model.h5 "$@"; }
# The same take as plain CSV.
"$mograd" export --in demo.h5 --seq "$take_seq" --out full_plain.csv --noisy > /dev/null
head -n 241 full_plain.csv > plain.csv

# Whole file and stream agree, for both layouts and the fixture (with a dropped frame).
for take in take.csv plain.csv "$fixtures/llf_60fps.csv"; do
  clean --in "$take" --out whole.csv > /dev/null
  clean --stream < "$take" > streamed.csv
  cmp whole.csv streamed.csv || fail "$take: --stream differs from the whole-file output"
done
clean --stream --in take.csv > streamed.csv
clean --in take.csv --out whole.csv > /dev/null
cmp whole.csv streamed.csv || fail "--stream --in FILE differs"
# Frames split over two threads, and bf16 weights: the same bytes, and different ones.
clean --stream --frame-threads 2 --in take.csv > two_threads.csv
cmp streamed.csv two_threads.csv || fail "--frame-threads 2 differs from one thread"
clean --stream --bf16 --in take.csv > bf16.csv
! cmp -s streamed.csv bf16.csv || fail "--bf16 gave the float32 output"

# Pass-through columns byte for byte; the model's channels (the plain header's) cleaned.
python3 - plain.csv take.csv streamed.csv <<'EOF'
import sys
channels = {c.lower() for c in open(sys.argv[1]).readline().strip().split(",")[1:]}
inp = [l.rstrip("\n").split(",") for l in open(sys.argv[2])]
out = [l.rstrip("\n").split(",") for l in open(sys.argv[3])]
assert len(inp) == len(out) == 241 and inp[0] == out[0], "header or row count"
changed = 0
for c, name in enumerate(inp[0]):
    a, b = [r[c] for r in inp[1:]], [r[c] for r in out[1:]]
    if name.lower() in channels:
        changed += any(abs(float(x) - float(y)) > 1e-6 for x, y in zip(a, b))
    else:
        assert a == b, f"pass-through column {name} changed"
assert changed >= 10, f"only {changed} channels changed"
EOF

# Written inside the weights' range [0, 1] by default; --raw keeps the estimate itself,
# which this barely trained model's leaves below 0 on resting channels.
clean --in take.csv --out raw.csv --raw > /dev/null
python3 - plain.csv streamed.csv raw.csv <<'EOF'
import sys
channels = {c.lower() for c in open(sys.argv[1]).readline().strip().split(",")[1:]}
def model_cells(path):
    rows = [l.rstrip("\n").split(",") for l in open(path)]
    cols = [c for c, name in enumerate(rows[0]) if name.lower() in channels]
    return [float(r[c]) for r in rows[1:] for c in cols]
clipped, raw = model_cells(sys.argv[2]), model_cells(sys.argv[3])
assert all(0 <= v <= 1 for v in clipped), "a cleaned cell outside [0, 1] by default"
outside = sum(not 0 <= v <= 1 for v in raw)
assert outside > 0, "--raw gave no cell outside [0, 1]: the test shows nothing"
assert all(abs(a - min(max(b, 0), 1)) < 1e-6 for a, b in zip(clipped, raw)), "default is not the clipped raw estimate"
EOF

# A dataset: same sequences, noisy = the input.
clean --in demo.h5 --out cleaned.h5 > /dev/null
[ "$("$mograd" info cleaned.h5 | grep sequences)" = "$("$mograd" info demo.h5 | grep sequences)" ] || fail "dataset"

# Flushed per row: the first cleaned row comes back before the last input row is sent.
mkfifo in.fifo out.fifo
clean --stream < in.fifo > out.fifo 2> fifo_err.txt &
pid=$!
exec 3> in.fifo 4< out.fifo
head -n 2 take.csv >&3
read -r -t 60 -u 4 header || fail "no header back"
read -r -t 60 -u 4 first || fail "no row back before the rest of the input was sent"
[ "$header" = "$(head -n 1 take.csv)" ] || fail "streamed header"
[ "$first" = "$(sed -n 2p streamed.csv)" ] || fail "first streamed row"
cat <&4 > rest.csv 3>&- &  # without the write end, or the stream never ends
reader=$!
tail -n +3 take.csv >&3
exec 3>&-
wait "$reader"
exec 4<&-
wait "$pid" || fail "stream exited with $?: $(cat fifo_err.txt)"
[ "$(cat rest.csv)" = "$(tail -n +3 streamed.csv)" ] || fail "rest of the streamed rows"

# Bad input: one error line, the rows before it written, non-zero.
expect_error() {  # NAME PATTERN ROWS_BEFORE < input
  if clean --stream > out.csv 2> err.txt; then fail "$1: exit 0"; fi
  [ "$(wc -l < err.txt)" -eq 1 ] || fail "$1: expected one error line, got: $(cat err.txt)"
  grep -q "$2" err.txt || fail "$1: error lacks '$2': $(cat err.txt)"
  [ "$(wc -l < out.csv)" -eq "$3" ] || fail "$1: expected $3 lines out before the error"
}
{ head -n 4 plain.csv; sed -n 5p plain.csv | sed 's/^\([^,]*\),[^,]*,/\1,abc,/'; } \
  | expect_error non-numeric "stdin:5: column 2 (.*): expected a number, found 'abc'" 4
{ head -n 4 plain.csv; sed -n 3p plain.csv; } | expect_error backwards "stdin:5: column 1 (time): time .* goes backwards" 4
{ head -n 3 take.csv; sed -n 4p take.csv | cut -d, -f1-20; } | expect_error ragged "stdin:4: expected 63 cells" 3
expect_error missing "stdin:1: the model needs .* channels that no column holds" 0 < "$fixtures/plain.csv"
{ head -n 2 take.csv; sed -n 2p take.csv; } | expect_error repeated "stdin:3: column 1 (Timecode): timecode .* repeats" 2
echo "clean --stream: ok"
