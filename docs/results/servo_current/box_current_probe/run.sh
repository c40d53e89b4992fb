#!/bin/bash
# Exploratory, tuning seeds only: the nine boxes of generalization tuning seeds 0-29 with the
# servo current (and the world's drawn current) at 2x and 3x today's 0.3 A.
cd /work/main
arm() {  # name current lo hi seeds...
  local name=$1 cur=$2 lo=$3 hi=$4; shift 4
  for s in "$@"; do
    .venv/bin/drake-hand generalize --seeds $s:$((s+1)) --no-replays --out /work/s24/$name \
      --scenario-text "{servo: {current_limit: $cur}, world: {servo_current_limit: [$lo, $hi]}}" \
      >> /work/s24/$name.log 2>&1
  done
}
arm gen_box_0.6 0.6 0.48 0.66 7 17 21 28 26 &
arm gen_box_0.6 0.6 0.48 0.66 11 29 23 18 &
wait
arm gen_box_0.9 0.9 0.72 0.99 7 17 21 28 26 &
arm gen_box_0.9 0.9 0.72 0.99 11 29 23 18 &
wait
