#!/bin/bash
# `mograd eval corpus` from the outside: a corpus against captures taken from itself (a
# Live Link Face CSV of a clean take, and a dataset of takes) gives a table, JSON rows with a
# verdict each, a figure, and mostly "inside" verdicts for its own clean motion; bad captures
# stop with one line naming the file.
# Usage: eval_corpus.sh MOGRAD WORK_DIR
set -euo pipefail
source "$(dirname "$0")/../support/shell_test.sh" "$@"

demo_corpus "$mograd"
seqs=$(demo_sequences 0 600)
set -- $seqs
[ $# -ge 2 ] || fail "the demo corpus has fewer than two sequences of 600 frames"
"$mograd" export --in demo.h5 --seq "$1" --out real1.csv --layout llf > /dev/null
"$mograd" export --in demo.h5 --seq "$2" --out real2.csv > /dev/null
"$mograd" import --csv real2.csv --out real2.h5 > /dev/null

"$mograd" eval corpus --data demo.h5 --real real1.csv --real real2.h5 --resamples 50 --svg fig.svg > table.txt
grep -Eq "^  clean +[0-9]+ of [0-9]+ statistics$" table.txt || fail "no summary: $(cat table.txt)"
grep -q "^ *blinks_per_minute_left " table.txt || fail "no blink row"
grep -q "<polyline" fig.svg || fail "empty figure"
"$mograd" eval corpus --data demo.h5 --real real1.csv --real real2.h5 --resamples 50 --json > rows.jsonl
python3 - rows.jsonl <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
stats = [r for r in rows if r["table"] == "realism"]
summary = [r for r in rows if r["table"] == "realism_summary"][0]
names = {r["statistic"] for r in stats}
for n in ("blinks_per_minute_left", "blink_depth_p50", "jaw_speed_p50", "mouth_speed_p99", "still_share",
          "spectral_slope_median", "correlation_distance"):
    assert n in names, n
for r in stats:
    assert r["clean_verdict"] in ("inside", "below", "above", "none", "n/a"), r
    assert "real_1" in r and "real_2" in r, r
# Its own clean motion: inside on most statistics (the captures are two of its takes).
assert summary["clean_measured"] >= 15, summary
assert summary["clean_inside"] >= 0.7 * summary["clean_measured"], summary
PY

# Bad captures: one line naming the file, non-zero.
expect_error() {  # NAME PATTERN ARGS...
  local name=$1 pattern=$2
  shift 2
  if "$mograd" eval corpus --data demo.h5 "$@" > out.txt 2> err.txt; then fail "$name: exit 0"; fi
  [ "$(wc -l < err.txt)" -eq 1 ] || fail "$name: expected one error line, got: $(cat err.txt)"
  grep -q "$pattern" err.txt || fail "$name: error lacks '$pattern': $(cat err.txt)"
}
printf 'time,foo,bar\n0,1,2\n0.1,1,2\n' > unrelated.csv
expect_error unrelated "unrelated.csv" --real unrelated.csv
python3 -c '
import sys
lines = open(sys.argv[1]).read().splitlines()
head, first = lines[0], lines[1].split(",")
out = [head] + [",".join([f"{i / 30:.4f}"] + first[1:]) for i in range(300)]
open(sys.argv[2], "w").write("\n".join(out) + "\n")' real2.csv still.csv
expect_error still "still.csv.*moves" --real still.csv
echo "eval corpus: ok"
