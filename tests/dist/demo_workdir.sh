# Sourced by the same-bits tests, with their arguments MOGRAD WORKDIR MPIRUN...: sets M (the
# mograd binary), mpirun (the launcher and its options) and here (this directory), and makes
# WORKDIR afresh, the working directory, holding a demo dataset demo.h5.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
M=$1 W=$2; shift 2
mpirun=("$@")
rm -rf "$W" && mkdir -p "$W" && cd "$W"
"$M" synth --preset demo --out demo.h5 > /dev/null
