#!/usr/bin/env bash
# Jobs whose ranks would not train the same thing are refused at start, with a message
# naming what differs: the options, the dataset's contents, too few chunks for the ranks,
# and a command that does not run spread out.
#   refusals.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W/a" "$W/b" && cd "$W" || exit 1
"$M" synth --preset demo --out a/demo.h5 --seed 1 > /dev/null || exit 1
"$M" synth --preset demo --out b/demo.h5 --seed 2 > /dev/null || exit 1
train=(train cleaner --hidden 16 --layers 1 --batches-per-epoch 2 --epochs 1 --quiet)

# refused MESSAGE COMMAND...: the command fails, and its output holds MESSAGE.
refused() {
  local want=$1; shift
  if "$@" > out.txt 2>&1; then echo "not refused: $*"; cat out.txt; exit 1; fi
  grep -q -- "$want" out.txt || { echo "refused without '$want': $*"; cat out.txt; exit 1; }
}

refused "the command line differs between rank 0 and rank 1" \
  "${mpirun[@]}" -np 1 "$M" "${train[@]}" --data a/demo.h5 --out x.h5 --seed 1 : \
                 -np 1 "$M" "${train[@]}" --data a/demo.h5 --out x.h5 --seed 2
# The same path on each "machine" (working directory), different contents.
refused "the dataset demo.h5 differs between rank 0 and rank 1" \
  "${mpirun[@]}" -np 1 -wdir "$W/a" "$M" "${train[@]}" --data demo.h5 --out x.h5 : \
                 -np 1 -wdir "$W/b" "$M" "${train[@]}" --data demo.h5 --out x.h5
refused "2 chunks cannot be spread over 3 ranks" \
  "${mpirun[@]}" -np 3 "$M" "${train[@]}" --data a/demo.h5 --out x.h5 --chunks 2
refused "2 chunks cannot be spread over 3 ranks" \
  "${mpirun[@]}" -np 3 "$M" train regressor --data a/demo.h5 --out r.h5 --epochs 1 --chunks 2 --quiet
refused "0 chunks cannot be spread over 2 ranks" \
  "${mpirun[@]}" -np 2 "$M" train inpaint --data a/demo.h5 --out g.h5 --epochs 1 --quiet
refused "mograd synth. runs in one process" \
  "${mpirun[@]}" -np 2 "$M" synth --preset demo --out s.h5
test ! -e x.h5 && test ! -e a/x.h5 && test ! -e r.h5 && test ! -e g.h5 && test ! -e s.h5 || { echo "a refused job wrote a checkpoint"; exit 1; }
