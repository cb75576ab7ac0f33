#!/usr/bin/env bash
# Seconds the test build takes after a one-line change (a comment appended) to FILE:
#   incremental_rebuild.sh CHECKOUT FILE      (FILE relative to CHECKOUT, committed there)
# It builds first so that only the change is timed, and restores FILE afterwards.
set -euo pipefail
cd "$1"
file=$2
cargo test --no-run -q >/dev/null 2>&1
echo "// probe" >> "$file"
start=$(date +%s.%N)
cargo test --no-run -q >/dev/null 2>&1 || { git checkout -q -- "$file"; exit 1; }
end=$(date +%s.%N)
git checkout -q -- "$file"
cargo test --no-run -q >/dev/null 2>&1
echo "$file: $(echo "$end - $start" | bc) s"
