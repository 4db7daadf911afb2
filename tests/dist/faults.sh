#!/usr/bin/env bash
# Faults stop an MPI training with an error, not a hang, and leave the last checkpoint
# loadable: a rank that stops answering (the others give up after MOGRAD_MPI_TIMEOUT),
# and a rank killed mid-training (mpirun ends the job; the training resumes in one process).
#   faults.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
"$M" synth --preset demo --out demo.h5 > /dev/null || exit 1
train=(train cleaner --data demo.h5 --hidden 16 --layers 1 --quiet)

# Rank 1 stops answering at its 12th exchange (a few batches in); rank 0 gives up after 3 s.
start=$(date +%s)
if timeout 60 "${mpirun[@]}" -x MOGRAD_TEST_MPI_STALL=1:12 -x MOGRAD_MPI_TIMEOUT=3 -np 2 "$M" --threads 1 "${train[@]}" \
     --batches-per-epoch 4 --epochs 5 --out stall.h5 > stall.txt 2>&1; then
  echo "a stalled rank did not stop the job"; cat stall.txt; exit 1
fi
elapsed=$(( $(date +%s) - start ))
grep -q "not every rank reached .* within 3 s" stall.txt || { echo "no timeout message"; cat stall.txt; exit 1; }
[ "$elapsed" -lt 50 ] || { echo "the stalled job took ${elapsed} s to stop"; exit 1; }

# A rank killed with SIGKILL once the first epoch is saved.
timeout 120 "${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --epochs 1000 --patience 0 --out kill.h5 > kill.txt 2>&1 &
job=$!
for _ in $(seq 600); do
  [ -e kill.last.h5 ] && break
  sleep 0.1
done
[ -e kill.last.h5 ] || { echo "no epoch finished"; cat kill.txt; exit 1; }
rank=$(pgrep -f "^$M .*--out kill.h5" | tail -n 1)
[ -n "$rank" ] || { echo "no rank to kill"; exit 1; }
kill -9 "$rank"
wait "$job"
rc=$?
[ "$rc" -ne 0 ] || { echo "the job with a killed rank exited 0"; cat kill.txt; exit 1; }
[ "$rc" -ne 124 ] || { echo "the job with a killed rank hung until the test's timeout"; cat kill.txt; exit 1; }
# The last checkpoint loads: one more epoch from it, in one process.
done_epochs=$(tail -n 1 kill.log.csv | cut -d, -f1)
"$M" --threads 1 "${train[@]}" --patience 0 --out kill.h5 --resume --epochs $((done_epochs + 1)) > resume.txt 2>&1 ||
  { echo "the last checkpoint did not resume"; cat resume.txt; exit 1; }
