#!/usr/bin/env bash
# `mpirun -np 2 mograd repro` hands the steps to both ranks and writes the report one process
# would: the same evaluation rows, the same claims; a failing step stops the job naming it;
# --resume reuses what finished.
#   repro.sh MOGRAD WORKDIR MPIRUN...
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1

"$M" --threads 1 repro --budget tiny --out one > one.txt || { cat one.txt; exit 1; }
timeout 200 "${mpirun[@]}" -np 2 "$M" --threads 1 repro --budget tiny --out two > two.txt 2>&1 || { cat two.txt; exit 1; }
/usr/bin/python3 "$here/same_repro.py" one two || exit 1
steps=26
grep -q "^\[repro $steps/$steps\]" two.txt && test -s two/report.html || { echo "no report"; cat two.txt; exit 1; }
[ "$(grep 'claims hold' one.txt | cut -d'(' -f1)" = "$(grep 'claims hold' two.txt | cut -d'(' -f1)" ] ||
  { echo "the claims differ"; grep 'claims hold' one.txt two.txt; exit 1; }
# Rank 0 printed the steps it ran, then every step again as it wrote the report: had it run
# every step, twice as many lines as steps.
lines=$(grep -c '^\[repro' two.txt)
[ "$lines" -lt $((2 * steps)) ] || { echo "rank 1 ran no step"; cat two.txt; exit 1; }
ls two/logs/*.claim > /dev/null 2>&1 && { echo "claims left behind"; exit 1; }

# Resumed, nothing runs again.
timeout 100 "${mpirun[@]}" -np 2 "$M" --threads 1 repro --budget tiny --out two --resume > resumed.txt 2>&1 ||
  { cat resumed.txt; exit 1; }
[ "$(grep -c 'finished by an earlier run' resumed.txt)" -ge 19 ] || { echo "resume ran steps again"; cat resumed.txt; exit 1; }

# A step that fails (a dataset that is not one) stops the job, naming the step.
echo "not a dataset" > bad.h5
if timeout 100 "${mpirun[@]}" -np 2 "$M" --threads 1 repro --budget tiny --data bad.h5 --out bad > bad.txt 2>&1; then
  echo "a failing step did not fail the job"; cat bad.txt; exit 1
fi
grep -q 'repro: step [0-9]* (train the .*) failed on rank [01] of 2' bad.txt || { echo "no step named"; cat bad.txt; exit 1; }
