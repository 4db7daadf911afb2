#!/usr/bin/env bash
# A training step in one process with 2 threads, on 2 MPI ranks with 1 thread each, and in
# one process with 1 thread (docs/distributed.md, "Measuring the scaling on one machine"; runs in bench/RESULTS.md): the cleaner's
# (MODEL=cleaner, the default) or the GAN's (MODEL=inpaint: 200-frame windows of the
# performance takes; the speech sentences, most shorter than a window, give few windows, most
# of them padded) or the editing networks' (MODEL=regressor: a step is one batch through each
# of its six stages, the regressor and the autoencoder of the three face groups, their logs'
# wall times summed).
# Not a test: a measurement. A step's time is the difference of two one-epoch trainings of
# SHORT and LONG batches, divided by LONG - SHORT, so that start-up, loading and validation
# cancel; ROUNDS alternate the configurations so that they share the machine's load.
#   [MODEL=inpaint] measure_scaling.sh MOGRAD DATA.h5 [SHORT LONG ROUNDS]
set -euo pipefail
M=$1 data=$2 short=${3:-6} long=${4:-18} rounds=${5:-2}
model=${MODEL:-cleaner}
case $model in
  cleaner) train=(train cleaner) ;;
  inpaint) train=(train inpaint --group performance --frames 200) ;;
  regressor) train=(train regressor) ;;
  *) echo "MODEL must be cleaner, inpaint or regressor, got '$model'" >&2; exit 2 ;;
esac
mpirun=(mpirun --allow-run-as-root --oversubscribe --bind-to none --mca btl self,tcp --mca btl_tcp_if_include lo
        --mca oob_tcp_if_include lo)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# seconds CONFIG BATCHES: the log's wall time of a one-epoch training (the regressor's: the
# sum over its stages' logs).
seconds() {
  local out=$work/$1_$2.h5 cmd=()
  case $1 in
    1x2) cmd=("$M" --threads 2) ;;
    2x1) cmd=("${mpirun[@]}" -np 2 "$M" --threads 1) ;;
    1x1) cmd=("$M" --threads 1) ;;
  esac
  "${cmd[@]}" "${train[@]}" --data "$data" --out "$out" --epochs 1 --batches-per-epoch "$2" --chunks 2 --quiet > /dev/null
  if [[ $model == regressor ]]; then
    for log in "${out%.h5}".runs/*.log.csv; do tail -n 1 "$log" | cut -d, -f2; done | awk '{ s += $1 } END { print s }'
  else
    tail -n 1 "${out%.h5}.log.csv" | cut -d, -f2
  fi
}

echo "config,round,seconds_per_step,load_1min"
for round in $(seq "$rounds"); do
  for config in 1x2 2x1 1x1; do
    a=$(seconds "$config" "$short")
    b=$(seconds "$config" "$long")
    awk -v c="$config" -v r="$round" -v a="$a" -v b="$b" -v n=$((long - short)) -v l="$(cut -d" " -f1 /proc/loadavg)" \
      'BEGIN { printf "%s,%s,%.3f,%s\n", c, r, (b - a) / n, l }'
  done
done
