#!/usr/bin/env bash
# A cleaner trained by 2 MPI ranks (one chunk each, one thread each) gives the bits of one
# process running the same 2 chunks on 2 threads; one resumed at another rank count too.
#   same_bits.sh MOGRAD WORKDIR MPIRUN...
source "$(dirname "$0")/demo_workdir.sh" "$@"
train=(train cleaner --data demo.h5 --hidden 16 --layers 1 --batches-per-epoch 4 --quiet)

"$M" --threads 2 "${train[@]}" --chunks 2 --out one.h5 --epochs 3
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 2 --out two.h5 --epochs 3
/usr/bin/python3 "$here/same_training.py" one.h5 two.h5
/usr/bin/python3 "$here/same_training.py" one.last.h5 two.last.h5

# Two epochs on 2 ranks, the third resumed in one process: the same as three in one.
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 2 --out resumed.h5 --epochs 2
"$M" --threads 1 "${train[@]}" --chunks 2 --out resumed.h5 --epochs 3 --resume
/usr/bin/python3 "$here/same_training.py" one.last.h5 resumed.last.h5

# Four chunks over 2 ranks (two each) equal four chunks in one process.
"$M" --threads 2 "${train[@]}" --chunks 4 --out four_one.h5 --epochs 1
"${mpirun[@]}" -np 2 "$M" --threads 1 "${train[@]}" --chunks 4 --out four_two.h5 --epochs 1
/usr/bin/python3 "$here/same_training.py" four_one.h5 four_two.h5
