#!/usr/bin/env bash
# One arm and seed of the memory / structure / reward measurements (BENCHMARKS.md, "Agents
# that remember", "A reward that does not pay for dawdling"): a curriculum (DR unless the
# flags give --method) for $STEPS protagonist steps (3 M unless set), then the suite and the
# held-out levels, greedily and 20 times with sampled actions each.
#   [STEPS=N] arm.sh QUADSEEK_BINARY OUT_DIR NAME SEED [ued flags…]   (then summary.py OUT_DIR)
set -uo pipefail
B=$1; root=$2; name=$3; seed=$4; shift 4
repo="$(cd "$(dirname "$0")/../../.." && pwd)"
out=$root/$name-s$seed
[ -f "$out/done" ] && exit 0
rm -rf "$out"; mkdir -p "$out"
case " $* " in *" --method "*) ;; *) set -- --method dr "$@" ;; esac
"$B" ued --env-steps "${STEPS:-3000000}" --seed "$seed" --out "$out/run" "$@" > "$out.log" 2>&1 || exit 1
P=$out/run/protagonist
for levels in levels levels_held_out; do
  "$B" eval --policy "$P" --levels "$repo/assets/$levels" --out "$out/$levels" >> "$out.log" 2>&1
  "$B" eval --policy "$P" --levels "$repo/assets/$levels" --mode sample --episodes 20 --out "$out/${levels}_sampled" >> "$out.log" 2>&1
done
touch "$out/done"
