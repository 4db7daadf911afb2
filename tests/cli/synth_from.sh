#!/bin/bash
# `mograd synth --from`: a user's takes become the clean tracks (their values kept), each a
# test sequence of the performance group with the tracker model's reading as its noisy twin;
# the same seed gives the same file, another seed another reading; bad uses are refused.
# Usage: synth_from.sh MOGRAD WORK_DIR
set -euo pipefail
source "$(dirname "$0")/../support/shell_test.sh" "$@"

demo_corpus "$mograd"
seqs=($(demo_sequences 30 300))
seq=${seqs[0]}
"$mograd" export --in demo.h5 --seq "$seq" --out take.csv > /dev/null

"$mograd" synth --from take.csv --tracker arkit --out a.h5 > /dev/null
"$mograd" synth --from take.csv --tracker arkit --out b.h5 > /dev/null
"$mograd" synth --from take.csv --tracker arkit --seed 2 --out c.h5 > /dev/null
"$mograd" synth --from take.csv --out thesis.h5 > /dev/null
/usr/bin/python3 - demo.h5 "$seq" a.h5 b.h5 c.h5 thesis.h5 <<'PY'
import sys
import h5py, numpy as np
demo, seq, a, b, c, thesis = sys.argv[1:]
clean = h5py.File(demo)["sequences"][seq]["clean"][()]
def take(path):
    f = h5py.File(path)
    (sid, s), = f["sequences"].items()
    assert s.attrs["split"] == "test" and s.attrs["group"] == "performance", dict(s.attrs)
    return s["clean"][()], s["noisy"][()]
ca, na = take(a)
assert np.abs(ca - clean).max() < 1e-5, "the take's values are not the clean track"
assert np.array_equal(na, take(b)[1]), "the same seed gave another reading"
assert not np.array_equal(na, take(c)[1]), "another seed gave the same reading"
err = lambda n: float(((n - ca) ** 2).mean())
assert 0 < err(na) < err(take(thesis)[1]) / 2, (err(na), err(take(thesis)[1]))
PY
if "$mograd" synth --from take.csv --preset demo --out x.h5 2> err.txt; then fail "--from with --preset accepted"; fi
grep -q "excludes" err.txt || fail "--from with --preset: $(cat err.txt)"
printf 'time,foo\n0,1\n0.1,1\n' > unrelated.csv
if "$mograd" synth --from unrelated.csv --out x.h5 2> err.txt; then fail "unrelated CSV accepted"; fi
grep -q "unrelated.csv" err.txt || fail "unrelated CSV: $(cat err.txt)"
[ ! -e x.h5 ] || fail "a refused synth left x.h5"
cp a.h5 take_copy.h5
if "$mograd" synth --from take_copy.h5 --out take_copy.h5 2> err.txt; then fail "--out over --from accepted"; fi
grep -q "same file as --from" err.txt || fail "--out over --from: $(cat err.txt)"
cmp a.h5 take_copy.h5 || fail "a refused synth changed its input"
echo "synth --from: ok"
