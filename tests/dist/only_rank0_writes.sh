#!/usr/bin/env bash
# Rank 0 alone writes a training's files: each rank of a 2-rank job runs in a directory of
# its own (as on machines that share no disk), and after each of the three trainings rank 1's
# holds no file, rank 0's the checkpoints and logs. (The regressor's ranks each make the
# empty M.runs/ directory, as every rank checks that --out's directory exists.)
# Resumed with rank 1 lacking those files, the regressor is refused by name.
#   only_rank0_writes.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W/rank0" "$W/rank1" && cd "$W" || exit 1
"$M" synth --preset demo --out demo.h5 > /dev/null || exit 1

# on_two_ranks ARGS...: `mograd --threads 1 ARGS` on 2 ranks, rank k in rankk/.
on_two_ranks() {
  timeout 120 "${mpirun[@]}" -np 1 -wdir "$W/rank0" "$M" --threads 1 "$@" : -np 1 -wdir "$W/rank1" "$M" --threads 1 "$@" \
    > out.txt 2>&1 || { echo "failed: $*"; cat out.txt; exit 1; }
}
on_two_ranks train cleaner --data ../demo.h5 --out c.h5 --hidden 16 --layers 1 --batches-per-epoch 2 --epochs 2 --quiet
on_two_ranks train regressor --data ../demo.h5 --out r.h5 --widths 8,16 --batch 8 --batches-per-epoch 2 --epochs 2 --chunks 2 --quiet
on_two_ranks train inpaint --data ../demo.h5 --out g.h5 --frames 48 --hidden 4 --batch 8 --batches-per-epoch 2 --epochs 2 --chunks 2 --quiet

written=$(cd rank1 && find . -type f)
[ -z "$written" ] || { echo "rank 1 wrote files:"; echo "$written"; exit 1; }
for f in c.h5 c.last.h5 c.log.csv r.h5 r.runs/lower_face.regressor.h5 r.runs/lower_face.autoencoder.last.h5 \
         r.runs/eyelids.regressor.log.csv g.h5 g.last.h5 g.log.csv; do
  test -s "rank0/$f" || { echo "rank 0 did not write $f"; ls -R rank0; exit 1; }
done

# Resumed, rank 1 finds none of rank 0's files: refused, naming the first stage's checkpoint,
# rather than letting rank 0 resume while rank 1 starts afresh.
reg=(train regressor --data ../demo.h5 --out r.h5 --widths 8,16 --batch 8 --batches-per-epoch 2 --epochs 3 --chunks 2 --quiet --resume)
if timeout 120 "${mpirun[@]}" -np 1 -wdir "$W/rank0" "$M" --threads 1 "${reg[@]}" : -np 1 -wdir "$W/rank1" "$M" --threads 1 "${reg[@]}" \
    > resumed.txt 2>&1; then
  echo "a resume that only rank 0 can make was not refused"; cat resumed.txt; exit 1
fi
want="whether r.runs/lower_face.regressor.last.h5 exists (to resume the stage) differs between rank 0 and rank 1 (present against absent)"
grep -qF -- "$want" resumed.txt || { echo "refused without '$want'"; cat resumed.txt; exit 1; }
