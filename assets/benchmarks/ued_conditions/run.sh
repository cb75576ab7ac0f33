#!/bin/bash
# Issue 37's experiment on two cores: two invocations sharing --out divide the runs, one
# core each. Six seeds of every method, then six more of DR and ACCEL, the best UED method
# at six seeds (`--only` keeps the other methods at six in the one report).
set -e
ARGS="experiment ued --out ued_conditions --resume --scale 0.75 --dynamics quadrotor \
  --reward geodesic_slack --design-conditions --cvar 1000 --conditions-grid --threads 1"
quadseek $ARGS --seeds 6 & sleep 20; quadseek $ARGS --seeds 6; wait
ONLY=$(for m in thesis paired plr sfl; do for s in 0 1 2 3 4 5; do printf '%s-s%s,' $m $s; done; done
       for m in dr accel; do for s in $(seq 0 11); do printf '%s-s%s,' $m $s; done; done)
quadseek $ARGS --seeds 12 --only "${ONLY%,}" & sleep 20; quadseek $ARGS --seeds 12 --only "${ONLY%,}"; wait
