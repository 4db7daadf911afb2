#!/bin/bash
# Writing never destroys what it should not (issue 22, item 2), through the program:
# 1. An output naming one of the command's inputs, by the same path, a symbolic link or a
#    hard link, is refused before any work, naming both options, and the input is unchanged:
#    import, export, train cleaner (its --out and its side file <out>.last.h5), train
#    regressor (a stage's checkpoint under <out>.runs/), eval cleaner
#    (a baseline it would save beside the model), inpaint, clean (a model and a CSV).
# 2. A symbolic link as output is followed: the file it points to is written, the link kept.
# 3. A FIFO is written in place (a reader gets the whole file) and stays a FIFO; /dev/null
#    takes the output and stays a character device; /dev/full makes export, import, clean,
#    synth and inpaint fail with "No space left on device" and stays a character device; the
#    three trainings refuse a device as --out before they start (no /dev/full.last.h5); a
#    directory is refused.
#
# Usage: output_safety.sh MOGRAD WORKDIR
set -euo pipefail
M=$1
W=$2
rm -rf "$W" && mkdir -p "$W" && cd "$W"
die() { echo "FAIL: $*"; exit 1; }

# expect_refused MESSAGE CMD...: CMD fails and its stderr holds MESSAGE.
expect_refused() {
  local message=$1
  shift
  if "$@" > out.txt 2> err.txt; then die "exit 0, expected a refusal: $*"; fi
  grep -qF -- "$message" err.txt || die "$*: expected '$message', got: $(cat err.txt)"
}
# unchanged FILE: FILE is byte for byte its copy FILE.orig.
unchanged() { cmp -s "$1" "$1.orig" || die "$1 was changed"; }
is_char_device() { [ -c "$1" ] || die "$1 is no longer a character device"; }
trap 'is_char_device /dev/null; is_char_device /dev/full' EXIT

"$M" synth --preset demo --out d.h5 > /dev/null
"$M" info --json d.h5 > info.txt
seq=$(sed -n 's/.*"sequence": "\([^"]*\)".*/\1/p' info.txt)
seq=${seq%%$'\n'*}
[ -n "$seq" ] || die "no sequence id in info --json: $(cat info.txt)"
"$M" export --in d.h5 --seq "$seq" --out take.csv --noisy > /dev/null
small=(--hidden 4 --layers 1 --batches-per-epoch 2 --epochs 1 --quiet)
"$M" --threads 1 train cleaner --data d.h5 --out c.h5 "${small[@]}" > /dev/null
"$M" --threads 1 train inpaint --data d.h5 --out ip.h5 --frames 48 --batch 8 "${small[@]}" > /dev/null
for f in d.h5 take.csv c.h5 ip.h5; do cp "$f" "$f.orig"; done
ln -s d.h5 d_link.h5
ln take.csv take_hard.csv

# 1. An output that is an input.
same="is the same file as"
expect_refused "--out take.csv $same --in take.csv" "$M" import --in take.csv --out take.csv
expect_refused "--out d.h5 $same --in d.h5" "$M" export --in d.h5 --seq "$seq" --out d.h5
expect_refused "--out d.h5 $same --in d_link.h5" "$M" export --in d_link.h5 --seq "$seq" --out d.h5
expect_refused "--out d.h5 $same --data d.h5" "$M" train cleaner --data d.h5 --out d.h5 "${small[@]}"
expect_refused "--out d_link.h5 $same --data d.h5" "$M" train cleaner --data d.h5 --out d_link.h5 "${small[@]}"
cp d.h5 m.last.h5 && cp m.last.h5 m.last.h5.orig
expect_refused "--out m.h5's side file m.last.h5 $same --data m.last.h5" \
  "$M" train cleaner --data m.last.h5 --out m.h5 "${small[@]}"
unchanged m.last.h5
[ ! -e m.h5 ] || die "train cleaner wrote m.h5 after refusing"
mkdir -p r.runs && cp d.h5 r.runs/lower_face.regressor.last.h5 && cp d.h5 r.runs/lower_face.regressor.last.h5.orig
expect_refused "--out r.h5's side file r.runs/lower_face.regressor.last.h5 $same --data r.runs/lower_face.regressor.last.h5" \
  "$M" train regressor --data r.runs/lower_face.regressor.last.h5 --out r.h5 --epochs 1
unchanged r.runs/lower_face.regressor.last.h5
[ ! -e r.h5 ] || die "train regressor wrote r.h5 after refusing"
expect_refused "--out d.h5 $same --in d.h5" "$M" inpaint --model ip.h5 --in d.h5 --seq "$seq" --mask 20:60 --out d.h5
cp d.h5 c.fc.h5 && cp c.fc.h5 c.fc.h5.orig
expect_refused "--model c.h5's side file c.fc.h5 $same --data c.fc.h5" "$M" eval cleaner --model c.h5 --data c.fc.h5
unchanged c.fc.h5
rm c.fc.h5
expect_refused "--out c.h5 $same --model c.h5" "$M" clean --model c.h5 --in take.csv --out c.h5
expect_refused "--out take.csv $same --in take.csv" "$M" clean --model c.h5 --in take.csv --out take.csv
expect_refused "--out take_hard.csv $same --in take.csv" "$M" clean --model c.h5 --in take.csv --out take_hard.csv
for f in d.h5 take.csv c.h5 ip.h5; do unchanged "$f"; done
echo "an output naming an input (path, symbolic link, hard link, side file) is refused in 8 commands; inputs unchanged"

# 2. A symbolic link as output: its target is written, the link stays.
ln -s cleaned_target.csv cleaned_link.csv
"$M" clean --model c.h5 --in take.csv --out cleaned_link.csv > /dev/null
[ -L cleaned_link.csv ] || die "the symbolic link cleaned_link.csv was replaced"
[ "$(readlink cleaned_link.csv)" = cleaned_target.csv ] || die "the link points elsewhere now"
read -r header < cleaned_target.csv
[[ $header == time,* ]] || die "the link's target is not the cleaned CSV: $header"
"$M" clean --model c.h5 --in take.csv --out cleaned_plain.csv > /dev/null
cmp -s cleaned_target.csv cleaned_plain.csv || die "the link's target differs from the same clean into a plain file"
ln -s ../"$(basename "$W")"/d_copy.h5 d_copy_link.h5
"$M" synth --preset demo --out d_copy_link.h5 > /dev/null
[ -L d_copy_link.h5 ] && [ -f d_copy.h5 ] || die "synth replaced the symbolic link d_copy_link.h5"
echo "a symbolic link as --out is followed (clean, synth): the target written, the link kept"

# 3. Files that are not regular files.
mkfifo pipe
cat pipe > from_pipe.csv &
reader=$!
"$M" export --in d.h5 --seq "$seq" --out pipe --noisy > /dev/null
wait $reader
[ -p pipe ] || die "the FIFO pipe was replaced"
cmp -s from_pipe.csv take.csv || die "the FIFO's reader did not get the exported CSV"
"$M" export --in d.h5 --seq "$seq" --out /dev/null > /dev/null
is_char_device /dev/null
mkdir out_dir
expect_refused "out_dir: is a directory" "$M" export --in d.h5 --seq "$seq" --out out_dir
if [ -w /dev/full ]; then
  expect_refused "No space left on device" "$M" export --in d.h5 --seq "$seq" --out /dev/full
  expect_refused "No space left on device" "$M" import --csv take.csv --out /dev/full
  expect_refused "No space left on device" "$M" clean --model c.h5 --in take.csv --out /dev/full
  expect_refused "No space left on device" "$M" synth --preset demo --out /dev/full
  expect_refused "No space left on device" "$M" inpaint --model ip.h5 --in d.h5 --seq "$seq" --mask 20:60 --out /dev/full
  for training in cleaner inpaint regressor; do
    expect_refused "/dev/full: is a device or a FIFO, not a file" "$M" train $training --data d.h5 --out /dev/full --epochs 1
  done
  [ ! -e /dev/full.last.h5 ] && [ ! -e /dev/full.log.csv ] || die "a training wrote side files beside /dev/full"
  is_char_device /dev/full
  echo "/dev/full: export, import, clean, synth and inpaint fail with ENOSPC, the trainings refuse it; still a device"
else
  echo "/dev/full is not writable here (not root?): its checks skipped"
fi
ls ./*.tmp.* > /dev/null 2>&1 && die "temporary files left: $(ls ./*.tmp.*)"
echo "a FIFO and /dev/null are written in place and stay what they were; a directory is refused"
