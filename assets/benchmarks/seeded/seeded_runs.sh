#!/usr/bin/env bash
# Seeded runs whose outputs a change meant to keep behaviour must not move:
#   seeded_runs.sh QUADSEEK_BINARY OUT_DIR   (absolute paths; OUT_DIR must not exist)
# then compare.py BEFORE_DIR AFTER_DIR (BENCHMARKS.md, "Behaviour kept through a refactor").
# Training runs pin --threads 1: a binary from before the flag trained on one thread.
set -euo pipefail
BIN=$1; OUT=$2
[ -e "$OUT" ] && { echo "$OUT exists: give a new folder" >&2; exit 2; }
mkdir -p "$OUT"
cd "$(dirname "$0")/../../.."
run() { name=$1; shift; echo "== $name: $*"; "$BIN" "$@" > "$OUT/$name.stdout" 2> "$OUT/$name.stderr" || { echo "FAILED $name"; cat "$OUT/$name.stderr"; }; }
run eval-grid eval --policy assets/policies/ppo_grid --grid thesis --out "$OUT/eval-grid"
run eval-suite eval --policy assets/policies/ppo_grid --levels assets/levels --episodes 3 --mode sample --out "$OUT/eval-suite"
run ppo train --threads 1 --env 2.2 --env-steps 150000 --seed 3 --eval-episodes 20 --out "$OUT/ppo"
run ppo-resumed train --resume "$OUT/ppo" --env-steps 250000 --eval-episodes 20 --out "$OUT/ppo-resumed"
run a2c-grid train --threads 1 --algo a2c --env grid --env-steps 60000 --seed 1 --eval-episodes 5 --out "$OUT/a2c-grid"
run dqn train --threads 1 --algo dqn --env 1.1 --env-steps 30000 --seed 2 --eval-episodes 10 --out "$OUT/dqn"
run level train --threads 1 --level assets/levels/u_trap.json --env-steps 60000 --seed 4 --eval-episodes 1 --out "$OUT/level"
run width train --threads 1 --env 1.2 --width 300 --env-steps 30000 --seed 5 --eval-episodes 5 --out "$OUT/width"
for m in dr paired plr accel sfl; do
  run ued-$m ued --threads 1 --method $m --env-steps 120000 --seed 2 --out "$OUT/ued-$m"
done
run ued-thesis ued --threads 1 --method thesis --antagonist "$OUT/ppo" --env-steps 300000 --seed 2 --out "$OUT/ued-thesis"
echo done
