#!/bin/bash
# Crash safety of a training, through the program (issue 10, item 4).
#
# 1. SIGKILL inside a checkpoint write: a cleaner trained for one epoch is resumed for a
#    second with MOGRAD_CRASH_AT_WRITE=k (train/io/atomic_file.h), which kills it at the k-th
#    step of its writes (every dataset and attribute of c.h5 and c.last.h5, their close,
#    flush, rename and the directory's flush, and the log's), for k = 1, 1 + STRIDE, ...
#    until a run gets through. After every kill the last checkpoint must load and resume:
#    `--resume` for one more epoch exits 0, and no temporary file of c.last.h5 is left.
# 2. SIGINT or SIGTERM in the middle of an epoch, in the cleaner's, the GAN's and the
#    regressor's loops: the run saves at the end of its batch and exits with 130 (143) and
#    one line saying so; `--resume` continues after that epoch.
#
# Usage: crash_safety.sh MOGRAD WORKDIR
set -u -m  # job control: a background job must not start with SIGINT ignored
M=$1
W=$2
STRIDE=${STRIDE:-7}
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
die() { echo "FAIL: $*"; exit 1; }

"$M" synth --preset demo --out demo.h5 > /dev/null || die "synth"
train() { "$M" --threads 1 train cleaner --data demo.h5 --out c.h5 --hidden 4 --layers 1 --batches-per-epoch 2 \
               --patience 0 --quiet "$@"; }
mkdir base && (cd base && ln -s ../demo.h5 . && train --epochs 1) || die "the first epoch"

# 1. SIGKILL at every STRIDE-th write step of the second epoch's checkpoints.
k=1
kills=0
while :; do
  rm -rf run && cp -r base run && cd run || die "copy"
  MOGRAD_CRASH_AT_WRITE=$k train --epochs 2 --resume 2> err.txt
  rc=$?
  if [ $rc -eq 0 ]; then cd ..; break; fi
  [ $rc -eq 137 ] || die "k=$k: exit $rc, expected SIGKILL (137): $(cat err.txt)"
  kills=$((kills + 1))
  train --epochs 3 --resume > /dev/null 2> err.txt || die "k=$k: the checkpoint left by the kill does not resume: $(cat err.txt)"
  ls c.last.h5.tmp.* > /dev/null 2>&1 && die "k=$k: a temporary file of c.last.h5 is left after the resumed run"
  cd .. || exit 1
  k=$((k + STRIDE))
  [ $k -lt 2000 ] || die "no run got through 2000 write steps"
done
[ $kills -ge 10 ] || die "only $kills kills landed inside the writes (expected many)"
echo "SIGKILL at $kills points of a checkpoint write: every time, the last checkpoint loaded and resumed"

# 2. SIGINT and SIGTERM mid-epoch, in each training loop: save, say so in one line, exit
#    128 + signal; the saved checkpoint resumes after the interrupted epoch.
# interrupt SIG LOG LAST TRAINING-ARGS...: signals once LOG exists (epoch 1 is done).
interrupt() {
  local sig=$1 log=$2 last=$3
  shift 3
  rm -rf sig && mkdir sig && cd sig && ln -s ../demo.h5 . || exit 1
  "$M" --threads 1 train "$@" --epochs 1000 --patience 0 --quiet 2> err.txt &
  local pid=$!
  for _ in $(seq 600); do [ -e "$log" ] && break; sleep 0.05; done
  kill -s "$sig" $pid
  wait $pid
  local rc=$? want
  want=$([ "$sig" = INT ] && echo 130 || echo 143)
  [ $rc -eq "$want" ] || die "$1 SIG$sig: exit $rc, expected $want: $(cat err.txt)"
  grep -q "^mograd: interrupted by SIG$sig in epoch [0-9]* after batch [0-9]* of [0-9]*: saved $last" err.txt ||
    die "$1 SIG$sig: message: $(cat err.txt)"
  [ "$(wc -l < err.txt)" -eq 1 ] || die "$1 SIG$sig: more than one line on stderr: $(cat err.txt)"
  local epoch
  epoch=$(sed -n 's/.* in epoch \([0-9]*\) .*/\1/p' err.txt)
  "$M" --threads 1 train "$@" --epochs $((epoch + 1)) --patience 0 --resume > out.txt 2>&1 ||
    die "$1 SIG$sig: the saved checkpoint does not resume: $(cat out.txt)"
  grep -q "resuming $last after epoch $epoch " out.txt || die "$1 SIG$sig: resumed from elsewhere: $(cat out.txt)"
  cd .. || exit 1
  echo "train $1, SIG$sig in epoch $epoch: saved, exit $rc, resumed"
}
interrupt INT c.log.csv c.last.h5 cleaner --data demo.h5 --out c.h5 --hidden 4 --layers 1
interrupt TERM c.log.csv c.last.h5 cleaner --data demo.h5 --out c.h5 --hidden 4 --layers 1
interrupt INT g.log.csv g.last.h5 inpaint --data demo.h5 --out g.h5 --guide visemes --frames 48 --hidden 4 --batch 8 \
  --batches-per-epoch 3
interrupt TERM m.runs/lower_face.regressor.log.csv m.runs/lower_face.regressor.last.h5 regressor --data demo.h5 \
  --out m.h5 --widths 4,4 --blocks 1
