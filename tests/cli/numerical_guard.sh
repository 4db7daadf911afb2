#!/bin/bash
# Numerical guards through the program (issue 10, item 5). MOGRAD_POISON_GRAD=E:B
# (train/loop/nonfinite_guard.h) writes a NaN into a gradient at epoch E, batch B; for each
# training (cleaner, the regressor's stages, Holden's, the GAN's D and G steps):
# - without --skip-nonfinite it stops with exit 1 and one error naming the step, the loss
#   terms with their values and the parameter, and the last checkpoint on disk is still the
#   epoch before (its attribute epoch is E - 1);
# - with --skip-nonfinite it finishes, the epoch's summary counting the skipped batch.
#
# Usage: numerical_guard.sh MOGRAD WORKDIR
set -u
M=$1
W=$2
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
die() { echo "FAIL: $*"; exit 1; }
epoch_of() { /usr/bin/python3 -c "import h5py, sys; print(h5py.File(sys.argv[1], 'r').attrs['epoch'])" "$1"; }

"$M" synth --preset demo --out demo.h5 > /dev/null || die "synth"

# check NAME LAST_CHECKPOINT PATTERN COMMAND...: stops at epoch 2 batch 1 (at step $STEP
# when set), keeps epoch 1.
check() {
  local name=$1 last=$2 pattern=$3
  shift 3
  rm -rf "$name" && mkdir "$name" && cd "$name" || exit 1
  MOGRAD_POISON_GRAD="2:1${STEP:+:$STEP}" "$M" --threads 1 "$@" --epochs 2 > out.txt 2> err.txt
  rc=$?
  [ $rc -eq 1 ] || die "$name: exit $rc, expected 1: $(cat err.txt)"
  [ "$(wc -l < err.txt)" -eq 1 ] || die "$name: expected one error line: $(cat err.txt)"
  grep -Eq "$pattern" err.txt || die "$name: the error does not match '$pattern': $(cat err.txt)"
  grep -q "the last good checkpoint $last (epoch 1) is untouched" err.txt || die "$name: $(cat err.txt)"
  [ "$(epoch_of "$last")" = 1 ] || die "$name: $last is not epoch 1's"

  MOGRAD_POISON_GRAD="2:1${STEP:+:$STEP}" "$M" --threads 1 "$@" --epochs 3 --skip-nonfinite > out.txt 2> err.txt ||
    die "$name --skip-nonfinite: $(cat err.txt)"
  grep -q "epoch 2 batch 1.*: skipped, not finite: " out.txt || die "$name: no skip line: $(cat out.txt)"
  grep -q "^epoch 2/3 .*skipped 1 non-finite batches" out.txt || die "$name: summary: $(cat out.txt)"
  grep -q "^epoch 3/3 " out.txt || die "$name: did not finish: $(cat out.txt)"
  cd .. || exit 1
  echo "$name: stopped with the step, terms and parameter named; skipped with --skip-nonfinite"
}

check cleaner c.last.h5 \
  "^mograd: error: train cleaner: epoch 2 batch 1: not finite: the loss terms are loss [0-9.e-]+, mse [0-9.e-]+, der [0-9.e-]+, dis [0-9.e-]+; the gradient of '[a-z_.0-9]+' holds nan" \
  train cleaner --data ../demo.h5 --out c.h5 --hidden 4 --layers 1 --batches-per-epoch 2 --patience 0
check regressor m.runs/lower_face.regressor.last.h5 \
  "^mograd: error: train regressor: \[train lower_face.regressor\] epoch 2 batch 1: not finite: the loss terms are mse [0-9.e-]+, penalty [0-9.e-]+; the gradient of 'regressor\.[a-z_.0-9]+' holds nan" \
  train regressor --data ../demo.h5 --out m.h5 --widths 4,4 --blocks 1 --patience 0
check holden h.runs/lower_face.holden_autoencoder.last.h5 \
  "^mograd: error: train regressor: \[train lower_face.holden_autoencoder\] epoch 2 batch 1: not finite: the loss terms are mse [0-9.e-]+, penalty [0-9.e-]+; the gradient of '[a-z_.0-9]+' holds nan" \
  train regressor --baseline holden --data ../demo.h5 --out h.h5 --patience 0
check inpaint g.last.h5 \
  "^mograd: error: train inpaint: epoch 2 batch 1 \(D step\): not finite: the loss terms are L_D [0-9.e-]+, real [0-9.e-]+, fake [0-9.e-]+, gp [0-9.e-]+; the gradient of 'disc\.[a-z_.0-9]+' holds nan" \
  train inpaint --data ../demo.h5 --out g.h5 --guide visemes --frames 48 --hidden 4 --batch 8 --batches-per-epoch 2
STEP="G step" check inpaint_g g.last.h5 \
  "^mograd: error: train inpaint: epoch 2 batch 1 \(G step\): not finite: the loss terms are L_G [0-9.e-]+, adv [0-9.e-]+, feat [0-9.e-]+, dis [0-9.e-]+; the gradient of 'gen\.[a-z_.0-9]+' holds nan" \
  train inpaint --data ../demo.h5 --out g.h5 --guide visemes --frames 48 --hidden 4 --batch 8 --batches-per-epoch 2

# An epoch whose only batch is skipped has no mean loss: its log cells are empty, never "nan".
rm -rf skipped_all && mkdir skipped_all && cd skipped_all || exit 1
MOGRAD_POISON_GRAD=2:1 "$M" --threads 1 train cleaner --data ../demo.h5 --out c.h5 --hidden 4 --layers 1 \
  --batches-per-epoch 1 --patience 0 --epochs 2 --skip-nonfinite > out.txt 2> err.txt || die "skipped_all: $(cat err.txt)"
grep -qi "nan\|inf" c.log.csv && die "skipped_all: the log holds a non-finite cell: $(cat c.log.csv)"
grep -Eq '^2,[0-9.]+,,,,,' c.log.csv || die "skipped_all: epoch 2's metrics are not empty: $(cat c.log.csv)"
cd .. || exit 1
echo "skipped_all: an epoch without a stepped batch logs empty cells"
