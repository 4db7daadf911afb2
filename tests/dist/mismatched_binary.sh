#!/usr/bin/env bash
# Ranks that run different mograd binaries are refused before any work: an MPMD job whose
# second rank runs a copy one appended byte longer stops with a message naming both files'
# sizes and digests, and writes nothing.
#   mismatched_binary.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
"$M" synth --preset demo --out demo.h5 > /dev/null || exit 1
cp "$M" mograd_copy && printf 'x' >> mograd_copy || exit 1
train=(--threads 1 train cleaner --data demo.h5 --out c.h5 --hidden 16 --layers 1 --batches-per-epoch 2 --epochs 1 --quiet)

if timeout 60 "${mpirun[@]}" -np 1 "$M" "${train[@]}" : -np 1 ./mograd_copy "${train[@]}" > out.txt 2>&1; then
  echo "two different binaries were not refused"; cat out.txt; exit 1
fi
# file_digest's "SIZE bytes, fnv1a HEX" of each binary, computed here.
digest() {
  /usr/bin/python3 -c '
import sys
h = 14695981039346656037
data = open(sys.argv[1], "rb").read()
for b in data:
    h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
print(f"{len(data)} bytes, fnv1a {h:016x}")' "$1"
}
want="the mograd binary differs between rank 0 and rank 1 ($(digest "$M") against $(digest mograd_copy))"
grep -qF -- "$want" out.txt || { echo "refused without '$want'"; cat out.txt; exit 1; }
[ ! -e c.h5 ] && [ ! -e c.log.csv ] || { echo "a refused job wrote files"; ls; exit 1; }
