#!/usr/bin/env bash
# A rank of `mpirun -np 2 mograd repro` whose process stops answering (SIGSTOP, as a machine
# that froze) stops the job within the timeout, with a message naming the rank and its step,
# instead of leaving the other waiting for ever.
#   repro_stopped_rank.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1

# Rank 1 stops itself at its first step (or wait); rank 0 gives up on it after 3 s of silence.
start=$(date +%s)
timeout 120 "${mpirun[@]}" -x MOGRAD_TEST_RANK_STOP=1 -x MOGRAD_MPI_TIMEOUT=3 -np 2 "$M" --threads 1 \
  repro --budget tiny --out stopped > stopped.txt 2>&1
rc=$?
elapsed=$(( $(date +%s) - start ))
# The stopped rank is this test's to end, should mpirun have left it (by its pid alone).
for pid in $(pgrep -f "^$M --threads 1 repro --budget tiny --out stopped$"); do kill -KILL "$pid" 2> /dev/null; done
[ "$rc" -ne 0 ] || { echo "a stopped rank did not stop the job"; cat stopped.txt; exit 1; }
[ "$rc" -ne 124 ] || { echo "the job with a stopped rank hung until the test's timeout"; cat stopped.txt; exit 1; }
grep -q "repro: rank 1 of 2 has not answered for [0-9]* s (MOGRAD_MPI_TIMEOUT 3 s), the last it said being " stopped.txt ||
  { echo "no message naming the rank"; cat stopped.txt; exit 1; }
grep -q "the last it said being \(on step [0-9]* (.*)\|waiting for every rank to finish .*\)" stopped.txt ||
  { echo "no step named"; cat stopped.txt; exit 1; }
[ "$elapsed" -lt 90 ] || { echo "the job took ${elapsed} s to stop"; exit 1; }
