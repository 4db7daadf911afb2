#!/usr/bin/env bash
# `mograd train inpaint --chunks 2` on 2 MPI ranks gives the bits of one process with the same
# chunks: both networks' weights, the critic's spectral-norm vectors, both Adam states, the
# generator state and the log (L_G, L_D and the gradient penalty's terms). Likewise with the
# WGAN loss, 4 chunks over 2 ranks, and a third epoch resumed on 2 ranks from one process's
# checkpoint against the same resume in one process (that a resume is the straight run's
# continuation is cli.inpaint_resume_continues_the_straight_run's).
#   inpaint_same_bits.sh MOGRAD WORKDIR MPIRUN...
source "$(dirname "$0")/demo_workdir.sh" "$@"
gan=(train inpaint --data demo.h5 --frames 48 --hidden 4 --batch 8 --batches-per-epoch 3 --quiet)

# pair NAME EPOCHS OPTIONS...: NAME_one in one process on 2 threads, NAME_two on 2 ranks.
pair() {
  local name=$1 epochs=$2; shift 2
  "$M" --threads 2 "${gan[@]}" --out "${name}_one.h5" --epochs "$epochs" "$@"
  "${mpirun[@]}" -np 2 "$M" --threads 1 "${gan[@]}" --out "${name}_two.h5" --epochs "$epochs" "$@"
  /usr/bin/python3 "$here/same_training.py" "${name}_one.h5" "${name}_two.h5"
  /usr/bin/python3 "$here/same_training.py" "${name}_one.last.h5" "${name}_two.last.h5"
}

pair hinge 2 --chunks 2
pair wgan 2 --chunks 2 --loss wgan
pair four 1 --chunks 4

for r in resumed_one resumed_two; do
  for f in .h5 .last.h5 .log.csv; do cp "hinge_one$f" "$r$f"; done
done
"$M" --threads 2 "${gan[@]}" --chunks 2 --out resumed_one.h5 --epochs 3 --resume
"${mpirun[@]}" -np 2 "$M" --threads 1 "${gan[@]}" --chunks 2 --out resumed_two.h5 --epochs 3 --resume
/usr/bin/python3 "$here/same_training.py" resumed_one.last.h5 resumed_two.last.h5
