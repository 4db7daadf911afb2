#!/usr/bin/env bash
# `mograd train regressor` on 2 MPI ranks (one chunk each) gives the bits of one process
# running the same 2 chunks: every stage's checkpoints (weights, BatchNorm statistics, Adam
# and generator state) and logs, and the finished model; likewise 4 chunks over 2 ranks, the
# Holden baseline, and a --resume on 2 ranks from checkpoints one process wrote.
#   regressor_same_bits.sh MOGRAD WORKDIR MPIRUN...
source "$(dirname "$0")/demo_workdir.sh" "$@"
train=(train regressor --data demo.h5 --widths 8,16 --blocks 1 --batch 32 --quiet)

# same_run A B: every stage's checkpoints and logs, and the models, are the same bits.
same_run() {
  local stage
  for stage in "$1".runs/*.h5; do
    /usr/bin/python3 "$here/same_training.py" "$stage" "$2.runs/$(basename "$stage")"
  done
  /usr/bin/python3 "$here/same_training.py" --model "$1.h5" "$2.h5"
}

"$M" --threads 2 "${train[@]}" --chunks 2 --out one.h5 --epochs 2
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 2 --out two.h5 --epochs 2
same_run one two

# A third epoch of every stage, resumed from one process's checkpoints: on 2 ranks as in one.
for r in resumed_one resumed_two; do cp -r one.runs "$r.runs"; done
"$M" --threads 2 "${train[@]}" --chunks 2 --out resumed_one.h5 --epochs 3 --resume
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 2 --out resumed_two.h5 --epochs 3 --resume
same_run resumed_one resumed_two

# Four chunks over 2 ranks (two each) equal four chunks in one process.
"$M" --threads 2 "${train[@]}" --chunks 4 --out four_one.h5 --epochs 1
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 4 --out four_two.h5 --epochs 1
same_run four_one four_two

# Holden et al.'s baseline (no BatchNorm; a frozen encoder in its second stage).
"$M" --threads 2 "${train[@]}" --baseline holden --chunks 2 --out holden_one.h5 --epochs 1
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --baseline holden --chunks 2 --out holden_two.h5 --epochs 1
same_run holden_one holden_two
