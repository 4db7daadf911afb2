# Sourced first by a shell test: `source tests/support/shell_test.sh MOGRAD WORK_DIR` sets
# `mograd` (the program) and `work`, makes WORK_DIR afresh and enters it, defines
# `fail MESSAGE`, and brings demo_corpus.sh's functions. The caller has set -euo pipefail.
mograd=$1 work=$2
source "$(dirname "${BASH_SOURCE[0]}")/demo_corpus.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
